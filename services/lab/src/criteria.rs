//! The written success criteria (services/lab/README.md states them the same way).
//!
//! A trial succeeds when the object was **grasped** when the motion started (at least
//! [`GraspCriteria::grasped_contacts`] fingertips on it at the reference, the thumb among them
//! where [`GraspCriteria::thumb_opposes`]), was **never dropped** (never farther than
//! [`GraspCriteria::drop_bound_m`] from the reference, never fewer than
//! [`GraspCriteria::held_contacts`] fingertips on it, or none of them the thumb, for longer
//! than [`GraspCriteria::contact_loss_s`]), is **held to the end** (the same in the last
//! sample) and, in the wrist rotation, its **in-hand displacement** from the reference stayed
//! below [`GraspCriteria::displacement_bound_m`].
//!
//! The thumb: every grasp of Sections VII-B and VII-C is a fingertip grasp with the thumb
//! opposing the fingers. Without it the fingers only press the object against the palm: a
//! cage, which holds it but through which no fingertip force closure exists and no Eq. 17
//! attractor moves it (a tumbler that slipped so, thumb off it, scored ≈ 100 % error in Table
//! II while counted as held).

use std::fmt;

use crate::trial::PoseSample;

/// Thresholds of a verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspCriteria {
    /// Fingertips on the object at the reference for it to count as grasped.
    pub grasped_contacts: u8,
    /// Fingertips on the object for it to count as held.
    pub held_contacts: u8,
    /// How long it may have fewer than `held_contacts` (or lose the thumb) before it counts as
    /// dropped (s).
    pub contact_loss_s: f64,
    /// The thumb must be one of the fingertips on it (opposition; see the module docs).
    pub thumb_opposes: bool,
    /// Farther than this from the reference: dropped (m).
    pub drop_bound_m: f64,
    /// The in-hand displacement must stay below this (m); `None`: not judged (in hand, where
    /// the object is meant to move).
    pub displacement_bound_m: Option<f64>,
}

impl GraspCriteria {
    /// Section VII-B's wrist rotation: held, never dropped, displaced less than 15 mm.
    pub fn wrist_rotation() -> GraspCriteria {
        GraspCriteria {
            grasped_contacts: 2,
            held_contacts: 2,
            contact_loss_s: 0.2,
            thumb_opposes: true,
            drop_bound_m: 0.040,
            displacement_bound_m: Some(0.015),
        }
    }

    /// Section VII-C's in-hand motions: held and never dropped (the error is measured, not
    /// judged).
    pub fn in_hand() -> GraspCriteria {
        GraspCriteria {
            displacement_bound_m: None,
            ..GraspCriteria::wrist_rotation()
        }
    }
}

/// How a trial ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Success: held to the end (within the displacement bound where judged).
    Held,
    /// Fewer fingertips than needed on it when the motion was to start, or not the thumb.
    NotGrasped {
        /// Fingertips on the object.
        contacts: u8,
        /// The thumb among them.
        thumb: bool,
    },
    /// Lost: at `t` s after the reference, for `why`.
    Dropped {
        /// Simulated seconds after the reference.
        t: f64,
        /// Why it counts as lost.
        why: String,
    },
    /// Held, but it moved farther in the hand than the bound (m).
    Displaced {
        /// Largest in-hand displacement (m).
        max: f64,
        /// The bound it exceeded (m).
        bound: f64,
    },
    /// The trial could not be judged (no object data, a service died, ...).
    Aborted {
        /// Why it could not be judged.
        why: String,
    },
}

impl Verdict {
    /// Whether the trial succeeded (held).
    pub fn is_success(&self) -> bool {
        matches!(self, Verdict::Held)
    }

    /// One word for CSV columns.
    pub fn kind(&self) -> &'static str {
        match self {
            Verdict::Held => "held",
            Verdict::NotGrasped { .. } => "not-grasped",
            Verdict::Dropped { .. } => "dropped",
            Verdict::Displaced { .. } => "displaced",
            Verdict::Aborted { .. } => "aborted",
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Verdict::Held => f.write_str("held"),
            Verdict::NotGrasped { contacts, thumb } => write!(
                f,
                "not grasped ({contacts} fingertips on it{})",
                if *thumb { "" } else { ", not the thumb" }
            ),
            Verdict::Dropped { t, why } => write!(f, "dropped at t = {t:.2} s ({why})"),
            Verdict::Displaced { max, bound } => write!(
                f,
                "displaced {:.1} mm in hand (bound {:.1} mm)",
                max * 1e3,
                bound * 1e3
            ),
            Verdict::Aborted { why } => write!(f, "aborted: {why}"),
        }
    }
}

/// Judges a grasp sample by sample (the runner after the reference, the demo live).
#[derive(Debug, Clone)]
pub struct GraspJudge {
    criteria: GraspCriteria,
    reference: Option<[f64; 3]>,
    dropped: Option<Verdict>,
    max_displacement: f64,
    last: Option<PoseSample>,
    /// Since when fewer than `held_contacts` fingertips touch it.
    loose_since: Option<f64>,
    rejected: u64,
}

impl GraspJudge {
    /// A judge of `criteria`, before any sample.
    pub fn new(criteria: GraspCriteria) -> GraspJudge {
        GraspJudge {
            criteria,
            reference: None,
            dropped: None,
            max_displacement: 0.0,
            last: None,
            loose_since: None,
            rejected: 0,
        }
    }

    /// The criteria it judges by.
    pub fn criteria(&self) -> &GraspCriteria {
        &self.criteria
    }

    /// The first sample fed is the reference; it is judged for the grasp.
    pub fn feed(&mut self, s: PoseSample) {
        if s.position.iter().any(|v| !v.is_finite()) || !s.t.is_finite() {
            self.rejected += 1;
            return;
        }
        let reference = match self.reference {
            Some(r) => r,
            None => {
                self.reference = Some(s.position);
                if (s.contacts < self.criteria.grasped_contacts || !self.opposed(&s))
                    && self.dropped.is_none()
                {
                    self.dropped = Some(Verdict::NotGrasped {
                        contacts: s.contacts,
                        thumb: s.thumb,
                    });
                }
                s.position
            }
        };
        let d = distance(&s.position, &reference);
        self.max_displacement = self.max_displacement.max(d);
        if self.dropped.is_none() {
            if d > self.criteria.drop_bound_m {
                self.dropped = Some(Verdict::Dropped {
                    t: s.t,
                    why: format!("{:.0} mm from where it was held", d * 1e3),
                });
            } else if !self.holds(&s) {
                let since = *self.loose_since.get_or_insert(s.t);
                if s.t - since > self.criteria.contact_loss_s {
                    self.dropped = Some(Verdict::Dropped {
                        t: s.t,
                        why: format!("{} for {:.2} s", Self::on_it(&s), s.t - since),
                    });
                }
            } else {
                self.loose_since = None;
            }
        }
        self.last = Some(s);
    }

    /// The thumb on it, where the criteria want it.
    fn opposed(&self, s: &PoseSample) -> bool {
        s.thumb || !self.criteria.thumb_opposes
    }

    /// Enough fingertips on it, the thumb among them where wanted.
    fn holds(&self, s: &PoseSample) -> bool {
        s.contacts >= self.criteria.held_contacts && self.opposed(s)
    }

    /// "3 fingertip(s) on it, not the thumb".
    fn on_it(s: &PoseSample) -> String {
        format!(
            "{} fingertip(s) on it{}",
            s.contacts,
            if s.thumb { "" } else { ", not the thumb" }
        )
    }

    /// Whether a reference was set.
    pub fn started(&self) -> bool {
        self.reference.is_some()
    }

    /// Displacement of the latest sample from the reference (m).
    pub fn displacement(&self) -> f64 {
        match (self.last, self.reference) {
            (Some(s), Some(r)) => distance(&s.position, &r),
            _ => 0.0,
        }
    }

    /// Largest displacement so far (m).
    pub fn max_displacement(&self) -> f64 {
        self.max_displacement
    }

    /// Samples refused (non-finite).
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Lost already (not grasped or dropped)?
    pub fn lost(&self) -> Option<&Verdict> {
        self.dropped.as_ref()
    }

    /// The verdict with the samples fed so far taken as the whole trial.
    pub fn verdict(&self) -> Verdict {
        if let Some(v) = &self.dropped {
            return v.clone();
        }
        let Some(last) = self.last else {
            return Verdict::Aborted {
                why: "no object pose after the reference".into(),
            };
        };
        if !self.holds(&last) {
            return Verdict::Dropped {
                t: last.t,
                why: format!("{} at the end", Self::on_it(&last)),
            };
        }
        match self.criteria.displacement_bound_m {
            Some(bound) if self.max_displacement >= bound => Verdict::Displaced {
                max: self.max_displacement,
                bound,
            },
            _ => Verdict::Held,
        }
    }

    /// One line for a status print: held or lost, displacement so far.
    pub fn summary(&self) -> String {
        if !self.started() {
            return "object: not grasped yet".into();
        }
        let state = match self.lost() {
            Some(v) => v.to_string(),
            None => "held".into(),
        };
        format!(
            "object: {state}, in-hand displacement {:.1} mm (max {:.1})",
            self.displacement() * 1e3,
            self.max_displacement * 1e3
        )
    }
}

/// Euclidean distance of two points (m).
pub(crate) fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(t: f64, x: f64, contacts: u8) -> PoseSample {
        PoseSample {
            t,
            position: [x, 0.0, 0.0],
            orientation: [1.0, 0.0, 0.0, 0.0],
            contacts,
            thumb: contacts > 0,
        }
    }

    #[test]
    fn a_cage_without_the_thumb_is_no_grasp() {
        let caged = |t: f64| PoseSample {
            thumb: false,
            ..at(t, 0.05, 3)
        };
        let mut never = GraspJudge::new(GraspCriteria::in_hand());
        never.feed(caged(0.0));
        assert_eq!(
            never.verdict(),
            Verdict::NotGrasped {
                contacts: 3,
                thumb: false
            }
        );
        assert!(never.verdict().to_string().contains("not the thumb"));
        let mut slipped = GraspJudge::new(GraspCriteria::in_hand());
        slipped.feed(at(0.0, 0.05, 4));
        for k in 1..40 {
            slipped.feed(caged(k as f64 * 0.01));
        }
        assert_eq!(slipped.verdict().kind(), "dropped", "{}", slipped.verdict());
        let mut brief = GraspJudge::new(GraspCriteria::in_hand());
        brief.feed(at(0.0, 0.05, 4));
        brief.feed(caged(0.1));
        brief.feed(at(0.2, 0.05, 4));
        assert_eq!(
            brief.verdict(),
            Verdict::Held,
            "a short lift of the thumb is not a drop"
        );
        let lenient = GraspCriteria {
            thumb_opposes: false,
            ..GraspCriteria::in_hand()
        };
        let mut cage_counts = GraspJudge::new(lenient);
        cage_counts.feed(caged(0.0));
        cage_counts.feed(caged(1.0));
        assert_eq!(cage_counts.verdict(), Verdict::Held);
    }

    #[test]
    fn a_steady_grasp_is_held() {
        let mut j = GraspJudge::new(GraspCriteria::wrist_rotation());
        for k in 0..100 {
            j.feed(at(k as f64 * 0.01, 0.05 + k as f64 * 1e-5, 4));
        }
        assert_eq!(j.verdict(), Verdict::Held);
        assert!((j.max_displacement() - 99e-5).abs() < 1e-12);
    }

    #[test]
    fn too_much_slip_fails_the_wrist_rotation_but_not_in_hand() {
        for (c, ok) in [
            (GraspCriteria::wrist_rotation(), false),
            (GraspCriteria::in_hand(), true),
        ] {
            let mut j = GraspJudge::new(c);
            j.feed(at(0.0, 0.05, 4));
            j.feed(at(1.0, 0.07, 4));
            assert_eq!(j.verdict().is_success(), ok, "{:?}", j.verdict());
        }
    }

    #[test]
    fn falling_out_or_losing_the_fingertips_is_a_drop() {
        let mut far = GraspJudge::new(GraspCriteria::in_hand());
        far.feed(at(0.0, 0.05, 4));
        far.feed(at(0.5, 0.10, 4));
        far.feed(at(0.6, 0.05, 4));
        assert_eq!(far.verdict().kind(), "dropped");
        let mut loose = GraspJudge::new(GraspCriteria::in_hand());
        loose.feed(at(0.0, 0.05, 4));
        for k in 1..40 {
            loose.feed(at(k as f64 * 0.01, 0.05, 1));
        }
        loose.feed(at(0.5, 0.05, 4));
        assert_eq!(loose.verdict().kind(), "dropped");
        let mut brief = GraspJudge::new(GraspCriteria::in_hand());
        brief.feed(at(0.0, 0.05, 4));
        brief.feed(at(0.1, 0.05, 1));
        brief.feed(at(0.2, 0.05, 3));
        assert_eq!(brief.verdict(), Verdict::Held, "a short loss is not a drop");
    }

    #[test]
    fn no_grasp_no_data_and_bad_samples() {
        let mut j = GraspJudge::new(GraspCriteria::wrist_rotation());
        assert_eq!(j.verdict().kind(), "aborted");
        assert!(j.summary().contains("not grasped yet"));
        j.feed(at(0.0, f64::NAN, 4));
        assert_eq!(j.rejected(), 1);
        j.feed(at(0.0, 0.05, 1));
        assert_eq!(
            j.verdict(),
            Verdict::NotGrasped {
                contacts: 1,
                thumb: true
            }
        );
    }
}
