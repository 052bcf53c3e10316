//! The track as an FMI co-simulation FMU (FMI 3.0 and 2.0).
//!
//! `railvib fmu` writes `railvib_track.fmu`: the model description made from
//! [`variables::variables`], the FMU library (the `railvib-fmu` package, `src/fmu/`), and in
//! `resources/` the resolved config, the `railvib` binary and `vehicle.json` (the config's
//! vehicle as matrices, for masters that want to reproduce it). Inside a master the library
//! runs a [`slave::Slave`] per instance: it starts `railvib track` as its own process and
//! speaks the step protocol to it as the vehicle side, one exchange per `doStep`.

pub mod description;
pub mod package;
pub mod slave;
pub mod variables;

/// Model identifier: the library's file name in `binaries/<platform>/` without `.so`.
pub const MODEL_IDENTIFIER: &str = "railvib_track";
/// File name of the FMU that `railvib fmu` writes.
pub const FMU_FILE: &str = "railvib_track.fmu";
/// The resolved config in `resources/`.
pub const RESOURCE_CONFIG: &str = "config.toml";
/// The railvib binary in `resources/`.
pub const RESOURCE_BINARY: &str = "railvib";
/// The vehicle matrices in `resources/`.
pub const RESOURCE_VEHICLE: &str = "vehicle.json";
/// File name of the FMU library as cargo builds it.
pub const LIBRARY_FILE: &str = "librailvib_fmu.so";

/// FMI standard version of an FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0 co-simulation.
    V2,
    /// FMI 3.0 co-simulation.
    V3,
}

impl FmiVersion {
    /// The platform folder of the binary in the FMU.
    pub fn platform_dir(self) -> &'static str {
        match self {
            Self::V2 => "linux64",
            Self::V3 => "x86_64-linux",
        }
    }

    /// `fmiVersion` of the model description.
    pub fn text(self) -> &'static str {
        match self {
            Self::V2 => "2.0",
            Self::V3 => "3.0",
        }
    }
}

/// The instantiation token (FMI 3) / GUID (FMI 2) of an FMU of config text `config` for
/// `version`: a digest of both and of railvib's version, in GUID form, so that a library and a
/// model description of different builds do not pair.
pub fn token(config: &str, version: FmiVersion) -> String {
    let mut a: u64 = 0xcbf2_9ce4_8422_2325;
    let mut b: u64 = 0x8422_2325_cbf2_9ce4;
    let text = format!("{}|{}|{config}", env!("CARGO_PKG_VERSION"), version.text());
    for byte in text.bytes() {
        a = (a ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
        b = (b ^ u64::from(byte))
            .wrapping_mul(0x0000_0001_0000_01b3)
            .rotate_left(7);
    }
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}
