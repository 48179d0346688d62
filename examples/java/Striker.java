// A JavaStrategy in the seed's form (section 7.2.1): every robot it controls drives at the
// ball, slowing down as it gets close and stopping 0.15 m from its centre, and turns to face
// it on the way. Positions are {x, y, theta} and speeds {vx, vy, omega}, in the global frame.
import java.util.HashMap;
import java.util.Map;

public class Striker extends com.easyRobots.engine.strategy.AbstractStrategy {
  private static final double TOP_SPEED = 1.2;   // m/s
  private static final double GAIN = 1.5;        // 1/s: speed per metre of distance
  private static final double STOP = 0.15;       // m
  private static final double TURN_GAIN = 2.0;   // 1/s: angular speed per radian of error

  @Override
  public Map<String, double[]> getSpeeds(Map<String, double[]> positions, Map<String, double[]> speeds) {
    double[] ball = positions.get(getReferencedEntities().get(0));
    Map<String, double[]> result = new HashMap<>();
    for (String robot : getControlledRobots()) {
      double[] p = positions.get(robot);
      double dx = ball[0] - p[0];
      double dy = ball[1] - p[1];
      double distance = Math.hypot(dx, dy);
      if (distance < STOP) {
        result.put(robot, new double[] {0, 0, 0});
        continue;
      }
      double speed = Math.min(TOP_SPEED, GAIN * distance);
      double error = Math.atan2(dy, dx) - p[2];
      error = Math.atan2(Math.sin(error), Math.cos(error)); // to (-pi, pi]
      result.put(robot, new double[] {speed * dx / distance, speed * dy / distance, TURN_GAIN * error});
    }
    return result;
  }
}
