//! Finger gaiting learned from demonstration (Section VII-D, Appendix D, Table III): the
//! demonstrations the sim's teacher makes, as the segmenter reads them ([`demonstration`]),
//! what it learned from them ([`summary`]), the plan run on the hand ([`execution`]) and the
//! perturbations of Fig. 18 ([`perturbation`]).

pub mod demonstration;
pub mod execution;
pub mod figure;
pub mod perturbation;
pub mod stance;
pub mod summary;
pub mod table;

pub use demonstration::{AssemblyStats, DemoRecording, SEGMENTER_FINGERS};
pub use execution::{
    ExecutionSettings, GoalCommand, Observation, PlanExecutor, SegmentLog, roll_about,
};
pub use figure::roll_and_roles;
pub use perturbation::{Disturb, Perturbation, PerturbationSchedule};
pub use stance::stance_margin;
pub use summary::plan_summary;
pub use table::{PAPER_TABLE_III, table_iii};
