//! The MPEG-4 tables in code agree with the source CSVs row by row.
use crate::common;

use faplay::mpeg4::{FAPS, FEATURE_POINTS, FapuKind, fap_by_name};

#[test]
fn fap_table_agrees_with_csv() {
    let rows = common::read_csv(&common::repo("assets/mpeg4/fap_table.csv"));
    assert_eq!(rows.len(), 68);
    // Numbered 1 to 68 in order, in the CSV and in code, so FAPS[n - 1] is FAP n.
    let numbers: Vec<u8> = (1..=68).collect();
    let csv_numbers: Vec<u8> = rows.iter().map(|r| r["fap"].parse().unwrap()).collect();
    assert_eq!(csv_numbers, numbers);
    assert_eq!(FAPS.iter().map(|f| f.number).collect::<Vec<_>>(), numbers);
    let mut clashes: Vec<u8> = Vec::new();
    for (row, f) in rows.iter().zip(FAPS.iter()) {
        let n: u8 = row["fap"].parse().unwrap();
        assert_eq!(f.number, n);
        assert_eq!(f.name, row["name"]);
        assert_eq!(f.description, row["description"]);
        assert_eq!(f.fapu.map_or("na", FapuKind::name), row["fapu"], "FAP {n}");
        let bi = match f.bidirectional {
            Some(true) => "B",
            Some(false) => "U",
            None => "na",
        };
        assert_eq!(bi, row["uni_bi"], "FAP {n}");
        assert_eq!(f.positive_motion, row["positive_motion"]);
        assert_eq!(f.group.to_string(), row["group"]);
        let fps: Vec<String> = if row["feature_point"] == "na" {
            vec![]
        } else {
            row["feature_point"]
                .split(',')
                .map(|s| s.trim().trim_end_matches('*').to_string())
                .collect()
        };
        assert_eq!(
            f.feature_points,
            fps.iter()
                .map(String::as_str)
                .collect::<Vec<_>>()
                .as_slice(),
            "FAP {n}"
        );
        let dir: Vec<f32> = row["xface_direction_xyz"]
            .split_whitespace()
            .map(|s| s.parse().unwrap())
            .collect();
        assert_eq!(f.direction.as_slice(), dir.as_slice(), "FAP {n}");
        assert_eq!(f.quant_step.to_string(), row["quant_step"]);
        let alias = &row["bifs_field_name_if_different"];
        assert_eq!(f.bifs_alias.unwrap_or(""), alias.as_str());
        // Its name looks up this very FAP, and so does its BIFS alias where it has one.
        assert_eq!(fap_by_name(f.name).map(|g| g.number), Some(n), "{}", f.name);
        if !alias.is_empty() {
            // Names win where BIFS reuses another FAP's name (53 and 54 take 6's and 7's).
            let owner = FAPS.iter().find(|g| g.name == alias.as_str());
            if owner.is_some() {
                clashes.push(n);
            }
            let want = owner.map_or(n, |g| g.number);
            assert_eq!(
                fap_by_name(alias).map(|g| g.number),
                Some(want),
                "alias {alias}"
            );
        }
    }
    assert_eq!(
        clashes,
        [53, 54],
        "FAPs whose BIFS name is another FAP's name"
    );
}

#[test]
fn feature_point_table_agrees_with_csv() {
    let rows = common::read_csv(&common::repo("assets/mpeg4/feature_points.csv"));
    assert_eq!(rows.len(), 84);
    for (row, p) in rows.iter().zip(FEATURE_POINTS.iter()) {
        assert_eq!(p.label, row["fp"]);
        assert_eq!(format!("{}.{}", p.group, p.index), row["fp"]);
        assert_eq!(p.description, row["description"]);
        let moved: Vec<u8> = row["moved_by_faps"]
            .split_whitespace()
            .map(|s| s.parse().unwrap())
            .collect();
        assert_eq!(p.moved_by, moved.as_slice(), "{}", p.label);
    }
    // Group sizes confirmed by visage FDP.cpp.
    let sizes: Vec<usize> = (2..=11)
        .map(|g| FEATURE_POINTS.iter().filter(|p| p.group == g).count())
        .collect();
    assert_eq!(sizes, [14, 14, 6, 4, 4, 1, 10, 15, 10, 6]);
}

#[test]
fn every_fap_names_a_feature_point_that_lists_it() {
    for f in FAPS.iter().skip(2) {
        for fp in f.feature_points {
            let p = FEATURE_POINTS.iter().find(|p| p.label == *fp).unwrap();
            assert!(
                p.moved_by.contains(&f.number)
                    || [23, 24, 25, 26, 27, 28, 48, 49, 50].contains(&f.number),
                "{} {fp}",
                f.number
            );
        }
    }
}

#[test]
fn coding_ranges_agree_with_csv() {
    let rows = common::read_csv(&common::repo("assets/mpeg4/fap_table.csv"));
    for (row, &r) in rows.iter().zip(faplay::mpeg4::CODING_RANGE.iter()) {
        let want: f32 = row["derived_max_abs_value_eq_Irange_x_quantstep"]
            .parse()
            .unwrap_or(0.0);
        assert_eq!(r, want, "FAP {}", row["fap"]);
    }
}
