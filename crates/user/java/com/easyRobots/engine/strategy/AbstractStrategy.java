package com.easyRobots.engine.strategy;

import java.util.Collections;
import java.util.List;
import java.util.Map;

/**
 * The base class of a JavaStrategy, as the seed's section 7.2.1 gives it: extend it and
 * override {@link #getSpeeds}. EasyRobots runs the subclass in a JVM of its own and calls
 * getSpeeds once per tick of the behaviour.
 *
 * <p>Arrays are in the global frame: a position is {x, y, theta} (metres, radians), a speed
 * {vx, vy, omega} (m/s, rad/s). Maps are keyed by the ids of the application file.
 */
public abstract class AbstractStrategy {
    // Set by the host just before it constructs the subclass, so that a constructor can
    // already read the ids.
    private static List<String> pendingControlled = Collections.emptyList();
    private static List<String> pendingReferenced = Collections.emptyList();

    private final List<String> controlledRobots;
    private final List<String> referencedEntities;

    protected AbstractStrategy() {
        controlledRobots = pendingControlled;
        referencedEntities = pendingReferenced;
    }

    static void prepare(List<String> controlled, List<String> referenced) {
        pendingControlled = Collections.unmodifiableList(controlled);
        pendingReferenced = Collections.unmodifiableList(referenced);
    }

    /**
     * This tick's speed for each controlled robot, from the positions and speeds of the
     * controlled robots and the referenced entities. A controlled robot missing from the
     * result is commanded to stand still.
     */
    public abstract Map<String, double[]> getSpeeds(
            Map<String, double[]> positions, Map<String, double[]> speeds);

    /** The ids of the robots this behaviour controls, in the order of the application file. */
    public List<String> getControlledRobots() {
        return controlledRobots;
    }

    /** The ids of the other entities this behaviour reads, in the order of the application file. */
    public List<String> getReferencedEntities() {
        return referencedEntities;
    }
}
