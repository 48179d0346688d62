//! Sub-loaders for `<sensor>`: plain and global sensors, the fusions and the predictor.

use std::time::Duration;

use easyrobots_core::model::{FusionMethod, GlobalSource};

use super::{Decl, Want};
use crate::raw::Spanned;
use crate::reader::{Cx, Reader};
use crate::values::Bound;

/// The period of a sensor that does not give one: 33 ms, a 30 Hz camera.
pub(crate) const DEFAULT_PERIOD: Duration = Duration::from_millis(33);

/// The confidence of a sensor that does not give one: full trust.
pub(crate) const DEFAULT_CONFIDENCE: f64 = 1.0;

/// A sensor before linking.
pub(crate) struct SensorDecl {
    pub confidence: f64,
    pub period: Duration,
    pub kind: SensorDeclKind,
}

pub(crate) enum SensorDeclKind {
    Plain,
    Global(GlobalSource),
    Fusion {
        managed: Spanned,
        fused: Vec<Spanned>,
        method: FusionMethod,
        bare: bool,
    },
    Prediction {
        managed: Spanned,
        reference: Option<Spanned>,
    },
}

impl SensorDecl {
    /// The sensors this one reads from, for the cycle check.
    pub fn sensor_refs(&self) -> impl Iterator<Item = &Spanned> {
        let (fused, reference): (&[Spanned], Option<&Spanned>) = match &self.kind {
            SensorDeclKind::Fusion { fused, .. } => (fused, None),
            SensorDeclKind::Prediction { reference, .. } => (&[], reference.as_ref()),
            _ => (&[], None),
        };
        fused.iter().chain(reference)
    }
}

/// What every sensor has: `confidence` and `period`.
fn common(r: &mut Reader, cx: &mut Cx, kind: Option<SensorDeclKind>) -> Option<Decl> {
    let confidence = r.number_or(cx, "confidence", Bound::Unit, DEFAULT_CONFIDENCE);
    let period = r.duration_or(cx, "period", DEFAULT_PERIOD, true);
    Some(Decl::Sensor(SensorDecl {
        confidence: confidence?,
        period: period?,
        kind: kind?,
    }))
}

pub(super) fn plain(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    common(r, cx, Some(SensorDeclKind::Plain))
}

pub(super) fn global(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    common(r, cx, Some(SensorDeclKind::Global(GlobalSource::Bare)))
}

pub(super) fn bare_fusion(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let kind = fusion(r, cx, Some(FusionMethod::Average), true);
    common(r, cx, kind)
}

pub(super) fn average_fusion(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let kind = fusion(r, cx, Some(FusionMethod::Average), false);
    common(r, cx, kind)
}

pub(super) fn fashion_fusion(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let method = r
        .duration(cx, "checkThreshold", true)
        .map(|check_threshold| FusionMethod::Fashion { check_threshold });
    let kind = fusion(r, cx, method, false);
    common(r, cx, kind)
}

fn fusion(
    r: &mut Reader,
    cx: &mut Cx,
    method: Option<FusionMethod>,
    bare: bool,
) -> Option<SensorDeclKind> {
    let managed = r.reference(cx, "managedEntityId", Want::Entity);
    let mut fused: Vec<Option<&Spanned>> =
        r.reference_children(cx, "fusionedSensorId", Want::Sensor);
    fused.extend(r.reference_children(cx, "fusedSensorId", Want::Sensor));
    if fused.is_empty() {
        cx.error(
            r.here(),
            "a sensor fusion needs at least one fused sensor",
            "no <fusionedSensorId>",
        )
        .help = Some(
            "list the fused sensors in order: <fusionedSensorId>sensorId</fusionedSensorId>".into(),
        );
        return None;
    }
    // Both spellings may be mixed; declared order is what counts.
    let mut fused: Vec<Spanned> = fused
        .into_iter()
        .collect::<Option<Vec<_>>>()?
        .into_iter()
        .cloned()
        .collect();
    fused.sort_by_key(|s| s.span.start);
    Some(SensorDeclKind::Fusion {
        managed: managed?,
        fused,
        method: method?,
        bare,
    })
}

pub(super) fn prediction(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let managed = r.reference(cx, "managedEntityId", Want::Entity);
    let reference = match r.text_opt("referenceSensorId") {
        None => Some(None),
        Some(_) => r.reference(cx, "referenceSensorId", Want::Sensor).map(Some),
    };
    let kind = match (managed, reference) {
        (Some(managed), Some(reference)) => Some(SensorDeclKind::Prediction { managed, reference }),
        _ => None,
    };
    common(r, cx, kind)
}
