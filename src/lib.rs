//! Cupola: walkthroughs of surveyed monuments and planar developments of frescoed domes.
//!
//! The geometry core (everything but [`app`]) is plain Rust over plain data and never imports
//! Bevy; [`app`] is the thin ECS shell that shows it. See ARCHITECTURE.md for the map.

pub mod app;
pub mod bvh;
pub mod cli;
pub mod contour;
pub mod curvature;
pub mod density;
pub mod falsecolour;
pub mod files;
pub mod generate;
pub mod georef;
pub mod gltf_io;
pub mod measure;
pub mod mesh;
pub mod mips;
pub mod progress;
pub mod scene;
pub mod segment;
pub mod survey;
pub mod topology;
pub mod walk;
pub mod zone_report;
pub mod zones;
