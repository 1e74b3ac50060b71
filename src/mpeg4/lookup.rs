//! Lookups into the MPEG-4 tables by number, name, alias or label.

use super::{FAPS, FEATURE_POINTS, FapInfo, FeaturePointInfo};

/// Number of FAPs in a FAP vector (FAP 1..=68).
pub const NUM_FAPS: usize = 68;

/// FAP by number 1..=68.
pub fn fap(number: u8) -> Option<&'static FapInfo> {
    (1..=NUM_FAPS as u8)
        .contains(&number)
        .then(|| &FAPS[number as usize - 1])
}

/// FAP by MPEG-4 name (`open_jaw`), BIFS alias (`stretch_l_corner`), `fapN`, or a bare number,
/// case-insensitive.
pub fn fap_by_name(name: &str) -> Option<&'static FapInfo> {
    let lower = name.trim().to_ascii_lowercase();
    let digits = lower.strip_prefix("fap").unwrap_or(&lower);
    if let Ok(n) = digits.parse::<u8>() {
        return fap(n);
    }
    // Names first: BIFS reuses FAP 6's Visual name `stretch_l_cornerlip` as FAP 53's field name.
    FAPS.iter()
        .find(|f| f.name == lower)
        .or_else(|| FAPS.iter().find(|f| f.bifs_alias == Some(lower.as_str())))
}

/// Where a FAP sits in a FAP vector (`[f32; NUM_FAPS]`, FAP n at n − 1), by any name
/// [`fap_by_name`] takes.
pub fn fap_slot(name: &str) -> Option<usize> {
    fap_by_name(name).map(|f| f.number as usize - 1)
}

/// A vector of shown values with the named FAPs set (values in each FAP's FAPU), the others
/// and every viseme and expression channel ([`super::Channel`]) 0; `None` when a name is no FAP.
pub fn fap_vector(named: &[(&str, f32)]) -> Option<[f32; super::NUM_CHANNELS]> {
    let mut v = [0.0; super::NUM_CHANNELS];
    for &(name, value) in named {
        v[fap_slot(name)?] = value;
    }
    Some(v)
}

/// Feature point by label ("2.10").
pub fn feature_point(label: &str) -> Option<&'static FeaturePointInfo> {
    FEATURE_POINTS.iter().find(|p| p.label == label)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_aliases_and_numbers_resolve() {
        assert_eq!(fap_by_name("open_jaw").unwrap().number, 3);
        assert_eq!(fap_slot("head_yaw"), Some(48));
        let v = fap_vector(&[("open_jaw", 2.0), ("49", 3.0)]).unwrap();
        assert_eq!((v[2], v[48], v.iter().sum::<f32>()), (2.0, 3.0, 5.0));
        assert_eq!(fap_vector(&[("smile", 1.0)]), None);
        assert_eq!(fap_by_name("OPEN_JAW").unwrap().number, 3);
        assert_eq!(fap_by_name("fap19").unwrap().number, 19);
        assert_eq!(fap_by_name("19").unwrap().number, 19);
        assert_eq!(fap_by_name("stretch_l_corner").unwrap().number, 6);
        assert_eq!(fap_by_name("stretch_l_cornerlip").unwrap().number, 6);
        // BIFS calls FAP 53 what Visual calls FAP 6's outer twin without `_o`.
        assert_eq!(fap_by_name("stretch_l_cornerlip_o").unwrap().number, 53);
        assert!(fap_by_name("fap69").is_none());
        assert!(fap_by_name("smile").is_none());
    }

    #[test]
    fn every_feature_point_of_a_fap_exists() {
        for f in &FAPS {
            for fp in f.feature_points {
                assert!(
                    feature_point(fp).is_some(),
                    "FAP {} names unknown point {fp}",
                    f.number
                );
            }
        }
    }
}
