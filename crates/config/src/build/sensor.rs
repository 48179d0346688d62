//! `<sensor>`: plain and global sensors, the fusions and the predictor, read and linked, and
//! the check for sensor cycles.

use std::ops::Range;
use std::time::Duration;

use easyrobots_core::model::{Fusion, FusionMethod, GlobalSource, Prediction, Sensor, SensorKind};

use super::link::{handle, Class, Linker};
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
    let confidence = r.number_or(cx, "confidence", Bound::UNIT, DEFAULT_CONFIDENCE);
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

pub(super) fn first_fresh_fusion(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let method = r
        .duration(cx, "checkThreshold", true)
        .map(|check_threshold| FusionMethod::FirstFresh { check_threshold });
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

impl Linker<'_, '_> {
    pub(super) fn sensor(&mut self, id: Spanned, s: SensorDecl) -> Option<Sensor> {
        let kind = match s.kind {
            SensorDeclKind::Plain => Some(SensorKind::Plain),
            SensorDeclKind::Global(g) => Some(SensorKind::Global(g)),
            SensorDeclKind::Fusion {
                managed,
                fused,
                method,
                bare,
            } => {
                let managed = self.resolve(&managed, Want::Entity, "managedEntityId");
                let mut handles = Vec::new();
                let mut all = true;
                for (i, f) in fused.iter().enumerate() {
                    // Averaging a sensor twice would silently double its weight.
                    if let Some(first) = fused[..i].iter().find(|g| g.value == f.value) {
                        let d = self.cx.error(
                            f.span.clone(),
                            format!("sensor fusion `{}` lists `{}` twice", id.value, f.value),
                            "listed again here",
                        );
                        d.help = Some("each fused sensor is listed once; remove this entry".into());
                        d.related
                            .push((first.span.clone(), "listed first here".into()));
                        all = false;
                        continue;
                    }
                    if f.value == id.value {
                        let d = self.cx.error(
                            f.span.clone(),
                            format!("sensor fusion `{}` fuses itself", id.value),
                            "this is the fusion's own id",
                        );
                        d.help = Some("a fusion combines other sensors; remove this entry".into());
                        d.related
                            .push((id.span.clone(), "the fusion is defined here".into()));
                        all = false;
                        continue;
                    }
                    match self.resolve(f, Want::Sensor, "fusionedSensorId") {
                        Some(h) => handles.push(handle(h)),
                        None => all = false,
                    }
                }
                match (managed, all) {
                    (Some(m), true) => Some(SensorKind::Fusion(Fusion {
                        managed: handle(m),
                        fused: handles,
                        method,
                        bare,
                    })),
                    _ => None,
                }
            }
            SensorDeclKind::Prediction { managed, reference } => {
                let managed = self.resolve(&managed, Want::Entity, "managedEntityId");
                let reference = match &reference {
                    None => Some(None),
                    Some(r) if r.value == id.value => {
                        self.cx
                            .error(
                                r.span.clone(),
                                format!("predictor `{}` references itself", id.value),
                                "this is the predictor's own id",
                            )
                            .help = Some("`referenceSensorId` names the sensor whose measurements the prediction starts from; name another sensor or leave it out".into());
                        None
                    }
                    Some(r) => self
                        .resolve(r, Want::Sensor, "referenceSensorId")
                        .map(|h| Some(handle(h))),
                };
                Some(SensorKind::Prediction(Prediction {
                    managed: handle(managed?),
                    reference: reference?,
                }))
            }
        };
        Some(Sensor {
            id: id.value,
            confidence: s.confidence,
            period: s.period,
            kind: kind?,
        })
    }

    /// Reports every cycle among sensors (fusion → fused, predictor → reference), once each,
    /// at the reference that closes it.
    pub(super) fn cycles(&mut self, edges: &[Vec<(usize, Range<usize>)>]) {
        #[derive(Clone, Copy, PartialEq)]
        enum Mark {
            New,
            Open,
            Done,
        }
        let n = edges.len();
        let mut mark = vec![Mark::New; n];
        let names: Vec<&str> = {
            let mut v = vec![""; n];
            for (id, s) in self.symbols {
                if s.class == Class::Sensor {
                    if let Some(i) = s.index.filter(|&i| i < n) {
                        v[i] = id.as_str();
                    }
                }
            }
            v
        };
        for start in 0..n {
            if mark[start] != Mark::New {
                continue;
            }
            // Iterative depth-first search: (node, next edge to look at), plus the path.
            let mut stack: Vec<(usize, usize)> = vec![(start, 0)];
            mark[start] = Mark::Open;
            while let Some(&mut (node, ref mut next)) = stack.last_mut() {
                let Some((to, span)) = edges[node].get(*next) else {
                    mark[node] = Mark::Done;
                    stack.pop();
                    continue;
                };
                *next += 1;
                let to = *to;
                if to >= n || to == node {
                    continue; // self-references are reported by the sensor itself
                }
                match mark[to] {
                    Mark::New => {
                        mark[to] = Mark::Open;
                        stack.push((to, 0));
                    }
                    Mark::Open => {
                        let from = stack.iter().position(|(s, _)| *s == to).unwrap_or(0);
                        let mut path: Vec<&str> =
                            stack[from..].iter().map(|(s, _)| names[*s]).collect();
                        path.push(names[to]);
                        let chain = path
                            .iter()
                            .map(|p| format!("`{p}`"))
                            .collect::<Vec<_>>()
                            .join(" -> ");
                        self.cx
                            .error(
                                span.clone(),
                                format!("sensor cycle: {chain}"),
                                format!("`{}` leads back to `{}`", names[node], names[to]),
                            )
                            .help = Some("a fusion or predictor cannot depend, directly or through others, on itself; break the cycle by removing one of these references".into());
                    }
                    Mark::Done => {}
                }
            }
        }
    }
}
