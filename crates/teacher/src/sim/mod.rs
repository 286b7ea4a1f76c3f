//! Abstract simulated students and the offline teaching experiment (notes §4): task-agnostic, so it
//! lives beside the teacher rather than with the kitchen.
//!
//! Layout: `student` (populations and learning dynamics), `run` (one seeded session of one student
//! with one teacher), `metrics` (aggregation into the reported numbers).

pub mod metrics;
pub mod run;
pub mod student;

pub use metrics::{summarize, MeanSe, Summary, EARLY_ROUNDS, MASTERY};
pub use run::{
    run_student, student_for, DecisionTimer, NoTimer, SimConfig, SimTeacher, StudentRun,
};
pub use student::{Scenario, Student};
