//! `railvib receptance` with `track.model = "plane"` needs nothing of its own any more: the
//! plane track is a [`HarmonicTrack`](crate::track::harmonic::HarmonicTrack) (its
//! Sherman–Morrison wheel update is [`WheelCoupling::RankOne`](crate::track::harmonic::WheelCoupling)),
//! swept by [`crate::track::harmonic::sweep`] like the beam, and its deflection shapes (CSV,
//! PNG, VTK) are written by [`crate::output::receptance`]. This module is empty and can go
//! with its `mod` line in `run/mod.rs`.
