//! The editor's state: the points being edited and which MPEG-4 point is selected. Edits are
//! data to data; the window turns clicks and keys into them.

use crate::head::{FeaturePoints, Label, SurfacePoint};
use crate::mpeg4::{FEATURE_POINTS, FeaturePointInfo};

/// Feature points under edit.
#[derive(Debug, Clone)]
pub struct PointEditor {
    pub points: FeaturePoints,
    /// Index into the MPEG-4 list ([`FEATURE_POINTS`]).
    pub selected: usize,
    /// Bumped by every edit, so a re-clone knows when it is stale.
    pub revision: u64,
    /// The revision last saved (or loaded).
    pub saved_revision: u64,
}

impl PointEditor {
    /// Starts on the first MPEG-4 point.
    pub fn new(points: FeaturePoints) -> PointEditor {
        PointEditor {
            points,
            selected: 0,
            revision: 0,
            saved_revision: 0,
        }
    }

    pub fn selected_info(&self) -> &'static FeaturePointInfo {
        &FEATURE_POINTS[self.selected]
    }

    pub fn selected_label(&self) -> Label {
        let info = self.selected_info();
        Label {
            group: info.group,
            index: info.index,
        }
    }

    /// Steps `by` places through the MPEG-4 list, wrapping at either end.
    pub fn step(&mut self, by: i32) {
        let n = FEATURE_POINTS.len() as i32;
        self.selected = (self.selected as i32 + by).rem_euclid(n) as usize;
    }

    /// Selects `label` when it is an MPEG-4 point.
    pub fn select(&mut self, label: Label) {
        if let Some(i) = FEATURE_POINTS
            .iter()
            .position(|p| p.group == label.group && p.index == label.index)
        {
            self.selected = i;
        }
    }

    /// Puts the selected point at `at` (a click, or a drag's new place).
    pub fn place(&mut self, at: SurfacePoint) {
        let label = self.selected_label();
        // Placed by hand: no longer a snapped position.
        self.points.snapped.remove(&label);
        if self.points.points.insert(label, at) != Some(at) {
            self.revision += 1;
        }
    }

    /// Removes the selected point; whether there was one.
    pub fn remove_selected(&mut self) -> bool {
        let label = self.selected_label();
        self.points.snapped.remove(&label);
        let had = self.points.points.remove(&label).is_some();
        self.revision += had as u64;
        had
    }

    /// Edits not yet saved.
    pub fn unsaved(&self) -> bool {
        self.revision != self.saved_revision
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn empty() -> FeaturePoints {
        FeaturePoints {
            source: "test".into(),
            points: BTreeMap::new(),
            anchors: Vec::new(),
            declared_fapu: None,
            snapped: BTreeMap::new(),
        }
    }

    #[test]
    fn stepping_wraps_through_the_mpeg4_list_and_placing_edits_the_selected_point() {
        let mut e = PointEditor::new(empty());
        assert_eq!(e.selected_label().to_string(), "2.1");
        e.step(-1);
        assert_eq!(
            e.selected_label().to_string(),
            "11.6",
            "wraps to the last point"
        );
        e.step(2);
        assert_eq!(e.selected_label().to_string(), "2.2");
        let at = SurfacePoint {
            mesh: 0,
            triangle: 3,
            barycentric: [0.2, 0.3, 0.5],
        };
        e.place(at);
        e.place(at);
        assert_eq!(e.revision, 1, "placing a point where it is changes nothing");
        assert!(e.unsaved());
        assert_eq!(e.points.points[&Label::parse("2.2").unwrap()], at);
        assert!(e.remove_selected() && !e.remove_selected());
        assert_eq!(e.revision, 2);
    }
}
