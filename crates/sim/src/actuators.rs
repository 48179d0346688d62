//! The simulated actuators: every physical controller of an application replaced by the
//! simulated world's motors.

use std::time::Duration;

use easyrobots_core::kinematics::WheelCommand;
use easyrobots_core::model::EntityHandle;
use easyrobots_runtime::WheelSink;

use crate::World;

/// The runtime's [`WheelSink`] in simulation: a robot's wheel speeds (or, for a holonomic robot,
/// its body twist) become the world's motor command at once, and drive it from the next step on.
pub struct Actuators<'a>(pub &'a mut World);

impl WheelSink for Actuators<'_> {
    fn send(&mut self, robot: EntityHandle, command: &WheelCommand, _now: Duration) {
        if command.limited.is_empty() {
            self.0.command_twist(robot, command.body);
        } else {
            self.0.command_wheels(robot, &command.limited);
        }
    }
}

/// The world is its own sink: the driver's plant hands it to the runtime directly.
impl WheelSink for World {
    fn send(&mut self, robot: EntityHandle, command: &WheelCommand, now: Duration) {
        Actuators(self).send(robot, command, now);
    }
}
