//! Sub-loader for `<simulation>` (SPEC §12): field size, start poses and simulated vision.

use std::time::Duration;

use easyrobots_core::model::Simulation;
use easyrobots_core::Pose;

use super::{Decl, Want};
use crate::raw::{Element, Spanned};
use crate::reader::{Cx, Reader};
use crate::values::Bound;

/// The `<simulation>` element before linking.
pub(crate) struct SimulationDecl {
    pub seed: u64,
    pub field_length: f64,
    pub field_width: f64,
    pub places: Vec<PlaceDecl>,
    pub vision: Vec<VisionDecl>,
}

/// A `<place>` before linking.
pub(crate) struct PlaceDecl {
    pub entity: Spanned,
    pub pose: Pose,
    pub radius_m: Option<f64>,
}

/// A `<vision>` before linking.
pub(crate) struct VisionDecl {
    pub sensor: Spanned,
    pub noise_m: f64,
    pub angle_noise_rad: f64,
    pub latency: Duration,
    pub drop_rate: f64,
}

pub(super) fn simulation(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let defaults = Simulation::default();
    let seed = match r.text_opt("seed") {
        None => Some(defaults.seed),
        Some(v) => match v.value.trim().parse::<u64>() {
            Ok(s) => Some(s),
            Err(_) => {
                cx.error(
                    v.span.clone(),
                    format!("invalid `seed`: `{}`", v.value.trim()),
                    "not a whole number",
                )
                .help = Some("the seed is a whole number from 0 to 18446744073709551615".into());
                None
            }
        },
    };
    let length = r.number_or(cx, "fieldLength", Bound::Positive, defaults.field_length);
    let width = r.number_or(cx, "fieldWidth", Bound::Positive, defaults.field_width);
    let places: Vec<Option<PlaceDecl>> = r
        .children("place")
        .into_iter()
        .map(|p| place(p, cx))
        .collect();
    let vision: Vec<Option<VisionDecl>> = r
        .children("vision")
        .into_iter()
        .map(|v| vision(v, cx))
        .collect();
    Some(Decl::Simulation(SimulationDecl {
        seed: seed?,
        field_length: length?,
        field_width: width?,
        places: places.into_iter().collect::<Option<_>>()?,
        vision: vision.into_iter().collect::<Option<_>>()?,
    }))
}

fn place(el: &Element, cx: &mut Cx) -> Option<PlaceDecl> {
    let mut r = Reader::new(el, cx);
    let entity = r.reference(cx, "entity", Want::Entity);
    let x = r.number(cx, "x", Bound::Finite);
    let y = r.number(cx, "y", Bound::Finite);
    let theta = r.number_or(cx, "theta", Bound::Finite, 0.0);
    let radius = match r.text_opt("radius") {
        None => Some(None),
        Some(_) => r.number(cx, "radius", Bound::Positive).map(Some),
    };
    r.finish(cx);
    Some(PlaceDecl {
        entity: entity?,
        pose: Pose::new(x?, y?, theta?),
        radius_m: radius?,
    })
}

fn vision(el: &Element, cx: &mut Cx) -> Option<VisionDecl> {
    let mut r = Reader::new(el, cx);
    let sensor = r.reference(cx, "sensor", Want::MeasuringSensor);
    let noise = r.number_or(cx, "noise", Bound::NonNegative, 0.0);
    let angle = r.number_or(cx, "angleNoise", Bound::NonNegative, 0.0);
    let latency = r.duration_or(cx, "latency", Duration::ZERO, false);
    let drop = r.number_or(cx, "dropRate", Bound::Unit, 0.0);
    r.finish(cx);
    Some(VisionDecl {
        sensor: sensor?,
        noise_m: noise?,
        angle_noise_rad: angle?,
        latency: latency?,
        drop_rate: drop?,
    })
}
