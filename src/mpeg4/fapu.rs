//! Facial Animation Parameter Units: face-relative distances that FAP values are counted in.
//!
//! ISO/IEC 14496-2 §6.1.5.3 (formulas as quoted by the Cal3D `Mpeg4FDP.h` header and Xface
//! `FDP.h`): IRISD0 = 3.1.y − 3.3.y, ES0 = 3.5.x − 3.6.x, ENS0 = 3.5.y − 9.15.y,
//! MNS0 = 9.15.y − 2.2.y, MW0 = 8.3.x − 8.4.x; each unit is the distance ÷ 1024; AU = 1e-5 rad.

use std::fmt;

/// Which unit a FAP is measured in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FapuKind {
    /// Iris diameter (upper to lower eyelid of the left eye) ÷ 1024.
    Irisd,
    /// Eye separation (pupil to pupil) ÷ 1024.
    Es,
    /// Eye–nose separation ÷ 1024.
    Ens,
    /// Mouth–nose separation ÷ 1024.
    Mns,
    /// Mouth width ÷ 1024.
    Mw,
    /// Angle unit, 1e-5 rad.
    Au,
}

impl FapuKind {
    pub const DISTANCES: [FapuKind; 5] = [
        FapuKind::Irisd,
        FapuKind::Es,
        FapuKind::Ens,
        FapuKind::Mns,
        FapuKind::Mw,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FapuKind::Irisd => "IRISD",
            FapuKind::Es => "ES",
            FapuKind::Ens => "ENS",
            FapuKind::Mns => "MNS",
            FapuKind::Mw => "MW",
            FapuKind::Au => "AU",
        }
    }

    /// The two feature points whose distance (along one axis) defines this unit, and the axis
    /// (0 = x, 1 = y). `None` for AU.
    pub fn defining_points(self) -> Option<(&'static str, &'static str, usize)> {
        match self {
            FapuKind::Irisd => Some(("3.1", "3.3", 1)),
            FapuKind::Es => Some(("3.5", "3.6", 0)),
            FapuKind::Ens => Some(("3.5", "9.15", 1)),
            FapuKind::Mns => Some(("9.15", "2.2", 1)),
            FapuKind::Mw => Some(("8.3", "8.4", 0)),
            FapuKind::Au => None,
        }
    }
}

/// The angle unit: 1e-5 radians per FAP unit.
pub const AU_RADIANS: f32 = 1e-5;

/// The five distance units of one head, in model units per FAP unit (distance ÷ 1024).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fapu {
    pub irisd: f32,
    pub es: f32,
    pub ens: f32,
    pub mns: f32,
    pub mw: f32,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FapuError {
    #[error("cannot compute FAPU: missing feature point(s) {}", .0.join(", "))]
    MissingPoints(Vec<String>),
    #[error(
        "FAPU {unit} is {value} (from {a} and {b}); it must be positive: are the feature points or the face's axes swapped?"
    )]
    NotPositive {
        unit: &'static str,
        value: f32,
        a: &'static str,
        b: &'static str,
    },
}

impl crate::exit::ExitCode for FapuError {
    /// Feature points that give no FAPU: an input problem.
    fn exit_code(&self) -> i32 {
        crate::exit::INPUT
    }
}

impl Fapu {
    /// From the five distances (IRISD0, ES0, ENS0, MNS0, MW0) in model units, as an Xface FDP
    /// header declares them.
    pub fn from_distances(irisd0: f32, es0: f32, ens0: f32, mns0: f32, mw0: f32) -> Fapu {
        Fapu {
            irisd: irisd0 / 1024.0,
            es: es0 / 1024.0,
            ens: ens0 / 1024.0,
            mns: mns0 / 1024.0,
            mw: mw0 / 1024.0,
        }
    }

    /// From feature-point positions in the face frame (+x the face's left, +y up). `point`
    /// returns a point's position by label. Every missing point is named in the error.
    pub fn from_points(point: impl Fn(&str) -> Option<[f32; 3]>) -> Result<Fapu, FapuError> {
        let mut missing: Vec<String> = Vec::new();
        let mut distance = |kind: FapuKind| -> f32 {
            let (a, b, axis) = kind.defining_points().expect("distance unit");
            match (point(a), point(b)) {
                (Some(pa), Some(pb)) => pa[axis] - pb[axis],
                (pa, pb) => {
                    for (label, p) in [(a, pa), (b, pb)] {
                        if p.is_none() && !missing.iter().any(|m| m == label) {
                            missing.push(label.to_string());
                        }
                    }
                    f32::NAN
                }
            }
        };
        let d: Vec<f32> = FapuKind::DISTANCES.iter().map(|&k| distance(k)).collect();
        if !missing.is_empty() {
            return Err(FapuError::MissingPoints(missing));
        }
        for (&k, &v) in FapuKind::DISTANCES.iter().zip(&d) {
            if !(v > 0.0) {
                let (a, b, _) = k.defining_points().expect("distance unit");
                return Err(FapuError::NotPositive {
                    unit: k.name(),
                    value: v,
                    a,
                    b,
                });
            }
        }
        Ok(Fapu::from_distances(d[0], d[1], d[2], d[3], d[4]))
    }

    /// Model units (or radians, for AU) per FAP unit.
    pub fn get(&self, kind: FapuKind) -> f32 {
        match kind {
            FapuKind::Irisd => self.irisd,
            FapuKind::Es => self.es,
            FapuKind::Ens => self.ens,
            FapuKind::Mns => self.mns,
            FapuKind::Mw => self.mw,
            FapuKind::Au => AU_RADIANS,
        }
    }

    /// Scale for one table channel: model units per FAP unit (radians for AU FAPs); 0 for FAPs
    /// 1 and 2; 1 for a head-defined viseme or expression ([`super::Channel`]), whose value is
    /// a weight.
    pub fn for_fap(&self, fap: u8) -> f32 {
        if super::Channel::of(fap).is_some_and(|c| c.is_weight()) {
            return 1.0;
        }
        super::fap(fap)
            .and_then(|f| f.fapu)
            .map_or(0.0, |k| self.get(k))
    }
}

impl fmt::Display for Fapu {
    /// Shows the distances (×1024) as a face author reads them.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "IRISD0 {:.4}  ES0 {:.4}  ENS0 {:.4}  MNS0 {:.4}  MW0 {:.4}",
            self.irisd * 1024.0,
            self.es * 1024.0,
            self.ens * 1024.0,
            self.mns * 1024.0,
            self.mw * 1024.0
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_points_are_each_named_once() {
        let err = Fapu::from_points(|l| match l {
            "3.1" | "3.3" | "3.5" | "3.6" | "2.2" | "8.3" | "8.4" => Some([0.0; 3]),
            _ => None,
        })
        .unwrap_err();
        assert_eq!(err, FapuError::MissingPoints(vec!["9.15".into()]));
    }

    #[test]
    fn distances_are_divided_by_1024() {
        let pts = |l: &str| -> Option<[f32; 3]> {
            Some(match l {
                "3.1" => [30.0, 12.0, 0.0],
                "3.3" => [30.0, 2.0, 0.0],
                "3.5" => [32.0, 7.0, 0.0],
                "3.6" => [-32.0, 7.0, 0.0],
                "9.15" => [0.0, -20.0, 0.0],
                "2.2" => [0.0, -35.0, 0.0],
                "8.3" => [25.0, -35.0, 0.0],
                "8.4" => [-25.0, -35.0, 0.0],
                _ => return None,
            })
        };
        let f = Fapu::from_points(pts).unwrap();
        assert_eq!(f.irisd * 1024.0, 10.0);
        assert_eq!(f.es * 1024.0, 64.0);
        assert_eq!(f.ens * 1024.0, 27.0);
        assert_eq!(f.mns * 1024.0, 15.0);
        assert_eq!(f.mw * 1024.0, 50.0);
        assert_eq!(f.get(FapuKind::Au), 1e-5);
    }

    #[test]
    fn a_mirrored_face_is_an_error_not_a_negative_unit() {
        let pts = |l: &str| -> Option<[f32; 3]> {
            Some(match l {
                "3.5" => [-32.0, 7.0, 0.0],
                "3.6" => [32.0, 7.0, 0.0],
                "3.1" | "8.3" => [1.0, 1.0, 0.0],
                _ => [0.0, 0.0, 0.0],
            })
        };
        assert!(matches!(
            Fapu::from_points(pts),
            Err(FapuError::NotPositive { .. })
        ));
    }
}
