//! Plane geometry in the one global frame of SPEC §2: metres, radians, θ counter-clockwise
//! from +X. Small `Copy` structs rather than a linear-algebra crate's types, so that the model,
//! the loader and the wire formats agree on field names (`vx`, `omega`) without conversions.

use std::f64::consts::{PI, TAU};

/// A point or a vector on the field plane, in metres (or m/s for a velocity).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec2 {
    /// X component.
    pub x: f64,
    /// Y component.
    pub y: f64,
}

impl Vec2 {
    /// The zero vector.
    pub const ZERO: Vec2 = Vec2 { x: 0.0, y: 0.0 };

    /// A vector from its components.
    pub const fn new(x: f64, y: f64) -> Self {
        Vec2 { x, y }
    }

    /// Euclidean length.
    pub fn norm(self) -> f64 {
        self.x.hypot(self.y)
    }

    /// Dot product.
    pub fn dot(self, other: Vec2) -> f64 {
        self.x * other.x + self.y * other.y
    }

    /// The z component of the 3-D cross product: positive when `other` lies counter-clockwise
    /// of `self`.
    pub fn cross(self, other: Vec2) -> f64 {
        self.x * other.y - self.y * other.x
    }

    /// This vector rotated counter-clockwise by `angle` radians.
    pub fn rotated(self, angle: f64) -> Vec2 {
        let (s, c) = angle.sin_cos();
        Vec2::new(c * self.x - s * self.y, s * self.x + c * self.y)
    }

    /// The unit vector along this one, or zero for the zero vector.
    pub fn normalized(self) -> Vec2 {
        let n = self.norm();
        if n > 0.0 {
            self * (1.0 / n)
        } else {
            Vec2::ZERO
        }
    }

    /// Distance between two points.
    pub fn distance(self, other: Vec2) -> f64 {
        (self - other).norm()
    }
}

impl std::ops::Add for Vec2 {
    type Output = Vec2;
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}

impl std::ops::AddAssign for Vec2 {
    fn add_assign(&mut self, o: Vec2) {
        self.x += o.x;
        self.y += o.y;
    }
}

impl std::ops::Sub for Vec2 {
    type Output = Vec2;
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}

impl std::ops::Mul<f64> for Vec2 {
    type Output = Vec2;
    fn mul(self, k: f64) -> Vec2 {
        Vec2::new(self.x * k, self.y * k)
    }
}

/// A pose `[x, y, θ]` in the global frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    /// X position, metres.
    pub x: f64,
    /// Y position, metres.
    pub y: f64,
    /// Heading, radians counter-clockwise from +X.
    pub theta: f64,
}

impl Pose {
    /// A pose from its components.
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Pose { x, y, theta }
    }

    /// The position part.
    pub fn position(self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }

    /// As the array `[x, y, θ]` used by traces and the API.
    pub fn to_array(self) -> [f64; 3] {
        [self.x, self.y, self.theta]
    }
}

/// A plane velocity `[vx, vy, ω]`: in the global frame unless a name says body frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Twist {
    /// Velocity along X, m/s.
    pub vx: f64,
    /// Velocity along Y, m/s.
    pub vy: f64,
    /// Angular velocity, rad/s counter-clockwise.
    pub omega: f64,
}

impl Twist {
    /// Standing still.
    pub const ZERO: Twist = Twist {
        vx: 0.0,
        vy: 0.0,
        omega: 0.0,
    };

    /// A twist from its components.
    pub const fn new(vx: f64, vy: f64, omega: f64) -> Self {
        Twist { vx, vy, omega }
    }

    /// The linear part.
    pub fn linear(self) -> Vec2 {
        Vec2::new(self.vx, self.vy)
    }

    /// Every component multiplied by `k`.
    pub fn scaled(self, k: f64) -> Twist {
        Twist::new(self.vx * k, self.vy * k, self.omega * k)
    }

    /// A global-frame twist seen from a body whose heading is `theta` (SPEC §2): the linear part
    /// is rotated by `-theta`, ω is the same in both frames.
    pub fn to_body(self, theta: f64) -> Twist {
        let v = self.linear().rotated(-theta);
        Twist::new(v.x, v.y, self.omega)
    }

    /// A body-frame twist expressed in the global frame, for a body whose heading is `theta`.
    pub fn to_global(self, theta: f64) -> Twist {
        let v = self.linear().rotated(theta);
        Twist::new(v.x, v.y, self.omega)
    }

    /// As the array `[vx, vy, ω]` used by traces and the API.
    pub fn to_array(self) -> [f64; 3] {
        [self.vx, self.vy, self.omega]
    }

    /// True when every component is finite.
    pub fn is_finite(self) -> bool {
        self.vx.is_finite() && self.vy.is_finite() && self.omega.is_finite()
    }
}

/// `angle` wrapped into (−π, π].
pub fn wrap_angle(angle: f64) -> f64 {
    let a = angle.rem_euclid(TAU);
    if a > PI {
        a - TAU
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_frame_of_a_robot_facing_plus_y() {
        // Facing +Y, a global +X velocity is to the robot's right: body (0, -1).
        let b = Twist::new(1.0, 0.0, 0.5).to_body(PI / 2.0);
        assert!((b.vx - 0.0).abs() < 1e-12 && (b.vy + 1.0).abs() < 1e-12);
        assert_eq!(b.omega, 0.5);
        let g = b.to_global(PI / 2.0);
        assert!((g.vx - 1.0).abs() < 1e-12 && g.vy.abs() < 1e-12);
    }

    #[test]
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI / 2.0 - TAU) + PI / 2.0).abs() < 1e-12);
        assert_eq!(wrap_angle(0.25), 0.25);
    }
}
