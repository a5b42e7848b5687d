//! Total-station survey points: reading and writing their CSV files, their codes, how densely
//! they cover a model's surfaces, and the model reconstructed from them.

pub mod codes;
pub mod density;
pub mod points;
pub mod reconstruct;
