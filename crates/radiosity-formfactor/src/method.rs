//! The estimator by name ([`MethodKind`]) and with its settings ([`Method`]), with presets.

use std::fmt;
use std::str::FromStr;

use crate::{AnalyticParams, Error, HemicubeParams, RaycastParams, Result};

/// The three estimators, by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MethodKind {
    /// Ray-cast sampling of the shooter (Wallace, Elmquist & Haines 1989): `raycast`.
    Raycast,
    /// The hemicube (Cohen & Greenberg 1985): `hemicube`.
    Hemicube,
    /// Analytic point-to-polygon with ray-estimated visibility (Baum et al. 1989): `analytic`.
    Analytic,
}

impl MethodKind {
    /// All methods, in a fixed order.
    pub const ALL: [MethodKind; 3] = [
        MethodKind::Raycast,
        MethodKind::Hemicube,
        MethodKind::Analytic,
    ];

    /// The method's name as the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            MethodKind::Raycast => "raycast",
            MethodKind::Hemicube => "hemicube",
            MethodKind::Analytic => "analytic",
        }
    }
}

impl fmt::Display for MethodKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for MethodKind {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        MethodKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| Error::UnknownMethod { name: s.to_owned() })
    }
}

/// An estimator with its settings. Build one with [`Method::new`], [`Method::draft`] or
/// [`Method::high`]; the fields of each variant's parameters are public for tuning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Ray casting.
    Raycast(RaycastParams),
    /// The hemicube.
    Hemicube(HemicubeParams),
    /// Analytic point-to-polygon.
    Analytic(AnalyticParams),
}

impl Method {
    /// The method with its default settings.
    pub fn new(kind: MethodKind) -> Self {
        match kind {
            MethodKind::Raycast => Method::Raycast(RaycastParams::default()),
            MethodKind::Hemicube => Method::Hemicube(HemicubeParams::default()),
            MethodKind::Analytic => Method::Analytic(AnalyticParams::default()),
        }
    }

    /// The method's quick setting.
    pub fn draft(kind: MethodKind) -> Self {
        match kind {
            MethodKind::Raycast => Method::Raycast(RaycastParams::draft()),
            MethodKind::Hemicube => Method::Hemicube(HemicubeParams::draft()),
            MethodKind::Analytic => Method::Analytic(AnalyticParams::draft()),
        }
    }

    /// The method's careful setting.
    pub fn high(kind: MethodKind) -> Self {
        match kind {
            MethodKind::Raycast => Method::Raycast(RaycastParams::high()),
            MethodKind::Hemicube => Method::Hemicube(HemicubeParams::high()),
            MethodKind::Analytic => Method::Analytic(AnalyticParams::high()),
        }
    }

    /// Which estimator this is.
    pub fn kind(&self) -> MethodKind {
        match self {
            Method::Raycast(_) => MethodKind::Raycast,
            Method::Hemicube(_) => MethodKind::Hemicube,
            Method::Analytic(_) => MethodKind::Analytic,
        }
    }

    /// Checks the settings' ranges.
    pub fn validate(&self) -> Result<()> {
        match self {
            Method::Raycast(p) => p.validate(),
            Method::Hemicube(p) => p.validate(),
            Method::Analytic(p) => p.validate(),
        }
    }
}

impl Default for Method {
    /// The hemicube at 256 pixels across: the fastest per shot on large meshes.
    fn default() -> Self {
        Method::new(MethodKind::Hemicube)
    }
}
