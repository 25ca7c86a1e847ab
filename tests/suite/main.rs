//! The integration tests, one binary (linking one test binary per file cost minutes of
//! every build): each module is one subject, as docs/testing.md lists them. Run one with
//! `cargo test --release --test suite MODULE::`.

mod common;

mod architecture;
mod attractors;
mod backlash_events;
mod backlash_gearbox;
mod backlash_response;
mod backlash_study;
mod campbell;
mod cli;
mod cli_ask_tell;
mod cli_design;
mod cli_guarantees;
mod dataset_columns;
mod dataset_guarantees;
mod dataset_identity;
mod dataset_library;
mod drives;
mod floquet;
mod gear_errors;
mod intervals;
mod kriging;
mod lanes;
mod mesh_shape;
mod modal;
mod mode_tracking;
mod model;
mod optimize;
mod optimize_global;
mod overflowing_steps;
mod peers;
mod report;
mod response_branches;
mod seed_case;
mod sensitivity;
mod slurm_cluster;
mod solver_exact;
mod solver_order;
mod spectrum;
mod stiffness_models;
mod study;
mod sweep;
mod transition;
mod variant_ids;
