//! Cupola's geometry core: plain Rust over plain data, with no Bevy anywhere in its
//! dependency tree (a test runs `cargo tree` to hold that). The app (`cupola`) is a thin ECS
//! shell over it; everything a test can check without a window lives here.
//!
//! The rooms, by the users' domains:
//! - [`geometry`]: triangle meshes, their incidence, the BVH that every pick and walk casts on;
//! - [`survey`]: total-station points, their CSV files and codes, survey density, and the model
//!   reconstructed from them;
//! - [`restoration`]: hotspots and the states of their proposed restorations;
//! - [`visit`]: walking physics, the camera model, picking with snapping, measurements;
//! - [`dome`]: curvature, contours, sectors, zones and their report;
//! - [`lighting`]: the lightmap atlas;
//! - [`raster`]: printed images — canvas, colour scales, font, mip chains;
//! - [`scene`]: scene files — the models, georeference, viewpoints, hotspots, tour, survey,
//!   sun, dome and lighting of a monument — read and validated in one go;
//! - [`io`]: file formats — glTF, CSV tables, atomic writes;
//! - [`generate`]: the bundled demo monuments;
//! - [`georef`]: the CRS and the `f64` local origin; [`progress`]: progress and cancel of
//!   long jobs.
//!
//! Parallel work goes through rayon, and every result is the same whatever the number of
//! threads and, where stated, whatever the order of the input.

pub mod dome;
pub mod drawing;
pub mod generate;
pub mod geometry;
pub mod georef;
pub mod io;
pub mod lighting;
pub mod progress;
pub mod raster;
pub mod restoration;
pub mod scene;
pub mod survey;
pub mod visit;
