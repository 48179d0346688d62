//! Wheel speeds to LEGO NXT motor powers, and the SETOUTPUTSTATE telegram that carries one.
//! Pure: the bridge's device threads write what these return.

use easyrobots_core::model::MacAddress;
use std::path::PathBuf;
use std::str::FromStr;

/// SETOUTPUTSTATE without a reply (LEGO's direct-command type 0x80, command 0x04).
pub const DIRECT_NO_REPLY: u8 = 0x80;
/// The SETOUTPUTSTATE command byte.
pub const SET_OUTPUT_STATE: u8 = 0x04;
/// Mode: MOTORON | BRAKE — power applied, and at power 0 the motor brakes instead of coasting.
pub const MODE_ON_BRAKE: u8 = 0x01 | 0x02;
/// Regulation IDLE: raw power, no speed regulation by the brick.
pub const REGULATION_IDLE: u8 = 0x00;
/// Run state RUNNING.
pub const RUN_STATE_RUNNING: u8 = 0x20;
/// The NXT's three outputs, A, B and C.
pub const OUTPUTS: u8 = 3;
/// Bytes of one SETOUTPUTSTATE as sent over Bluetooth: the 2-byte length, then 12.
pub const PACKET_BYTES: usize = 14;

/// One SETOUTPUTSTATE packet: the Bluetooth 2-byte little-endian length (12), then the
/// telegram `0x80 0x04 port power mode regulation turn runstate tacho(4, LE)`, with mode
/// MOTORON|BRAKE, regulation IDLE, turn 0, run state RUNNING and tacho limit 0 (run forever).
pub fn set_output_state(port: u8, power: i8) -> [u8; PACKET_BYTES] {
    [
        12,
        0,
        DIRECT_NO_REPLY,
        SET_OUTPUT_STATE,
        port,
        power as u8,
        MODE_ON_BRAKE,
        REGULATION_IDLE,
        0,
        RUN_STATE_RUNNING,
        0,
        0,
        0,
        0,
    ]
}

/// The packets that stop a brick: power 0 on each of its three outputs (braking).
pub fn stop_packets() -> Vec<u8> {
    (0..OUTPUTS).flat_map(|p| set_output_state(p, 0)).collect()
}

/// How a robot's wheel speeds become powers on its brick's outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct MotorModel {
    /// The output (0 = A, 1 = B, 2 = C) each wheel drives, in wheel order.
    pub ports: Vec<u8>,
    /// +1 or −1 per wheel, in wheel order: −1 for a motor mounted so that positive power turns
    /// the wheel backwards.
    pub signs: Vec<i8>,
    /// The wheel speed, rad/s, that full power (100) gives.
    pub full_speed_rad_s: f64,
    /// Powers whose magnitude is below this (0…100) are sent as 0: too weak to turn the wheel,
    /// they would only draw stall current.
    pub dead_band: u8,
}

/// The default speed at full power: 170 rpm, the commonly quoted no-load speed of an NXT
/// motor at 9 V (17.8 rad/s). Measure yours: a loaded motor on a tired battery is slower.
pub const DEFAULT_FULL_SPEED_RAD_S: f64 = 170.0 * std::f64::consts::TAU / 60.0;

impl Default for MotorModel {
    /// Wheels 1, 2, 3 on outputs A, B, C, all positive, 170 rpm at full power, no dead band.
    fn default() -> Self {
        MotorModel {
            ports: vec![0, 1, 2],
            signs: vec![1, 1, 1],
            full_speed_rad_s: DEFAULT_FULL_SPEED_RAD_S,
            dead_band: 0,
        }
    }
}

impl MotorModel {
    /// The power for one wheel: `sign × clamp(round(speed / full × 100), −100, 100)`, zero
    /// when its magnitude is below the dead band.
    pub fn power(&self, wheel: usize, speed: f64) -> i8 {
        let raw = (speed / self.full_speed_rad_s * 100.0)
            .round()
            .clamp(-100.0, 100.0);
        // NaN clamps to NaN and casts to 0: no power for a speed that is not a number.
        let p = raw as i8;
        if p.unsigned_abs() < self.dead_band {
            return 0;
        }
        p * self.signs.get(wheel).copied().unwrap_or(1)
    }

    /// The packets for a frame's wheel speeds: one SETOUTPUTSTATE per configured wheel (a
    /// wheel the frame does not carry gets 0), in wheel order.
    pub fn packets(&self, speeds: &[f32]) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.ports.len() * PACKET_BYTES);
        for (i, &port) in self.ports.iter().enumerate() {
            let speed = speeds.get(i).copied().map_or(0.0, f64::from);
            out.extend_from_slice(&set_output_state(port, self.power(i, speed)));
        }
        out
    }
}

/// One robot of the bridge: its address, its serial device and its motors.
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeRobot {
    /// The brick's Bluetooth address, as clients name it.
    pub mac: MacAddress,
    /// Its serial device (`/dev/rfcommN`).
    pub device: PathBuf,
    /// Its motor model.
    pub motor: MotorModel,
}

/// Why a robot's description does not parse; the text says what to write instead.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct SpecError(pub String);

impl FromStr for BridgeRobot {
    type Err = SpecError;

    /// `MAC=DEVICE` then options separated by commas or spaces: `ports=ABC` (the output of
    /// each wheel), `signs=+-+` (one per wheel), `fullSpeed=17.8` (rad/s at full power),
    /// `deadBand=5` (power below which 0 is sent).
    fn from_str(s: &str) -> Result<Self, SpecError> {
        let err = |m: String| Err(SpecError(m));
        let mut parts = s
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|p| !p.is_empty());
        let Some(first) = parts.next() else {
            return err("an empty robot: expected MAC=DEVICE".into());
        };
        let Some((mac, device)) = first.split_once('=') else {
            return err(format!(
                "{first:?} is not MAC=DEVICE (e.g. 00:16:53:01:4E:3B=/dev/rfcomm0)"
            ));
        };
        let Ok(mac) = mac.parse::<MacAddress>() else {
            return err(format!(
                "{mac:?} is not a Bluetooth address (six hex pairs, e.g. 00:16:53:01:4E:3B)"
            ));
        };
        if device.is_empty() {
            return err(format!("no device for {mac} (e.g. {mac}=/dev/rfcomm0)"));
        }
        let mut motor = MotorModel::default();
        let mut signs = None;
        for opt in parts {
            let Some((key, value)) = opt.split_once('=') else {
                return err(format!("{opt:?} is not KEY=VALUE"));
            };
            match key {
                "ports" => {
                    let ports: Option<Vec<u8>> = value
                        .chars()
                        .map(|c| match c.to_ascii_uppercase() {
                            'A' => Some(0),
                            'B' => Some(1),
                            'C' => Some(2),
                            _ => None,
                        })
                        .collect();
                    match ports {
                        Some(p) if !p.is_empty() && p.len() <= 3 => motor.ports = p,
                        _ => {
                            return err(format!(
                            "ports={value:?}: one to three of the letters A, B, C, one per wheel"
                        ))
                        }
                    }
                }
                "signs" => {
                    let s: Option<Vec<i8>> = value
                        .chars()
                        .map(|c| match c {
                            '+' => Some(1),
                            '-' => Some(-1),
                            _ => None,
                        })
                        .collect();
                    match s {
                        Some(s) if !s.is_empty() => signs = Some(s),
                        _ => return err(format!("signs={value:?}: one + or - per wheel")),
                    }
                }
                "fullSpeed" => match value.parse::<f64>() {
                    Ok(v) if v.is_finite() && v > 0.0 => motor.full_speed_rad_s = v,
                    _ => {
                        return err(format!(
                            "fullSpeed={value:?}: the wheel speed at full power, rad/s, > 0"
                        ))
                    }
                },
                "deadBand" => match value.parse::<u8>() {
                    Ok(v) if v <= 100 => motor.dead_band = v,
                    _ => return err(format!("deadBand={value:?}: a power from 0 to 100")),
                },
                _ => {
                    let known = ["ports", "signs", "fullSpeed", "deadBand"];
                    let help = easyrobots_core::text::did_you_mean(key, known, "option");
                    return err(format!("unknown option {key:?}: {help}"));
                }
            }
        }
        match signs {
            Some(s) if s.len() != motor.ports.len() => {
                return err(format!(
                    "{} signs for {} wheels: give one per wheel",
                    s.len(),
                    motor.ports.len()
                ))
            }
            Some(s) => motor.signs = s,
            None => motor.signs = vec![1; motor.ports.len()],
        }
        Ok(BridgeRobot {
            mac,
            device: PathBuf::from(device),
            motor,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_robot_with_every_option_parses_to_what_it_says() {
        let r: BridgeRobot =
            "00:16:53:01:4e:3b=/dev/rfcomm2, ports=cb signs=-+ fullSpeed=12.5,deadBand=7"
                .parse()
                .unwrap();
        assert_eq!(r.mac, MacAddress([0, 0x16, 0x53, 1, 0x4e, 0x3b]));
        assert_eq!(r.device, PathBuf::from("/dev/rfcomm2"));
        assert_eq!(
            r.motor,
            MotorModel {
                ports: vec![2, 1],
                signs: vec![-1, 1],
                full_speed_rad_s: 12.5,
                dead_band: 7,
            }
        );
        let d: BridgeRobot = "00-16-53-01-4E-3B=/dev/rfcomm0".parse().unwrap();
        assert_eq!(d.motor, MotorModel::default());
        assert!((DEFAULT_FULL_SPEED_RAD_S - 17.802).abs() < 1e-3);
    }

    #[test]
    fn each_bad_part_of_a_robot_is_named_with_what_to_write() {
        let mac = "00:16:53:01:4E:3B";
        let cases = [
            ("", "an empty robot: expected MAC=DEVICE"),
            (
                "/dev/rfcomm0",
                "\"/dev/rfcomm0\" is not MAC=DEVICE (e.g. 00:16:53:01:4E:3B=/dev/rfcomm0)",
            ),
            (
                "00:16=/dev/x",
                "\"00:16\" is not a Bluetooth address (six hex pairs, e.g. 00:16:53:01:4E:3B)",
            ),
            (
                "00:16:53:01:4E:3B=",
                "no device for 00:16:53:01:4E:3B (e.g. 00:16:53:01:4E:3B=/dev/rfcomm0)",
            ),
        ];
        for (spec, message) in cases {
            assert_eq!(
                spec.parse::<BridgeRobot>().unwrap_err().0,
                message,
                "{spec:?}"
            );
        }
        let options = [
            (
                "ports",
                "ports=\"ABD\": one to three of the letters A, B, C, one per wheel",
            ),
            (
                "ports=ABCA",
                "ports=\"ABCA\": one to three of the letters A, B, C, one per wheel",
            ),
            ("signs=+x", "signs=\"+x\": one + or - per wheel"),
            ("signs=+-", "2 signs for 3 wheels: give one per wheel"),
            (
                "fullSpeed=0",
                "fullSpeed=\"0\": the wheel speed at full power, rad/s, > 0",
            ),
            (
                "fullSpeed=inf",
                "fullSpeed=\"inf\": the wheel speed at full power, rad/s, > 0",
            ),
            ("deadBand=101", "deadBand=\"101\": a power from 0 to 100"),
            (
                "deadband=5",
                "unknown option \"deadband\": did you mean `deadBand`?",
            ),
            ("speed", "\"speed\" is not KEY=VALUE"),
        ];
        for (opt, message) in options {
            let opt = if opt == "ports" { "ports=ABD" } else { opt };
            let spec = format!("{mac}=/dev/rfcomm0,{opt}");
            assert_eq!(
                spec.parse::<BridgeRobot>().unwrap_err().0,
                message,
                "{spec}"
            );
        }
    }

    #[test]
    fn powers_follow_the_documented_formula() {
        let m = MotorModel {
            ports: vec![0, 1],
            signs: vec![1, -1],
            full_speed_rad_s: 8.0,
            dead_band: 10,
        };
        // 4 / 8 × 100 = 50; −1 / 8 × 100 = −12.5 → −13 (half away from zero); 0.7 → 8.75 → 9,
        // inside the dead band → 0; 80 → 1000 → 100; NaN → 0.
        assert_eq!(m.power(0, 4.0), 50);
        assert_eq!(m.power(0, -1.0), -13);
        assert_eq!(m.power(1, -1.0), 13);
        assert_eq!(m.power(0, 0.7), 0);
        assert_eq!(m.power(1, 80.0), -100);
        assert_eq!(m.power(0, f64::NAN), 0);
        assert_eq!(
            set_output_state(2, -13),
            [12, 0, 0x80, 0x04, 2, 0xf3, 0x03, 0, 0, 0x20, 0, 0, 0, 0]
        );
    }
}
