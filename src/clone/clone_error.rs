//! Why cloning could not start or finish; every cause is a problem of the input heads.

use super::rbf::RbfError;
use crate::mpeg4::FapuError;

#[derive(Debug, thiserror::Error)]
pub enum CloneError {
    #[error("the target head needs feature points {} to clone FATs (they define its FAPU); give them in its .fp.json", .0.join(", "))]
    MissingPoints(Vec<String>),
    #[error(
        "only {found} feature points are shared by source and target; cloning needs at least {needed} spread over the face (the RBFs need 4 not coplanar, the face's regions each need their own){}{}",
        list("missing on the target", missing),
        list("dropped as misplaced", misplaced)
    )]
    TooFewPairs {
        found: usize,
        needed: usize,
        /// Points the source has and the target lacks.
        missing: Vec<String>,
        /// Target points dropped as implausible.
        misplaced: Vec<String>,
    },
    #[error("target FAPU: {0}")]
    Fapu(#[from] FapuError),
    #[error("fitting the {which} interpolant: {source}")]
    Rbf {
        which: &'static str,
        source: RbfError,
    },
    #[error("fitting {which}: {source}")]
    Fit {
        which: &'static str,
        source: crate::geometry::NicpError,
    },
    #[error("the {which} head's skin has no triangles")]
    NoSkin { which: &'static str },
    #[error("only {found} feature points are shared with the template head; fitting it needs 5")]
    TemplatePoints { found: usize },
    #[error(
        "the {found} feature points shared with the template head do not fix a similarity (all in one place, or not finite)"
    )]
    TemplateAlign { found: usize },
}

/// "; what: a b c", or nothing for an empty list.
fn list(what: &str, labels: &[String]) -> String {
    match labels.is_empty() {
        true => String::new(),
        false => format!("; {what}: {}", labels.join(" ")),
    }
}

/// Every cause lies in the heads or their feature points: even a singular fit comes from
/// points placed so that no interpolant passes through them.
impl crate::exit::ExitCode for CloneError {
    fn exit_code(&self) -> i32 {
        crate::exit::INPUT
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exit::ExitCode;

    #[test]
    fn every_clone_error_is_an_input_error() {
        let errors = [
            CloneError::MissingPoints(vec!["3.1".into()]),
            CloneError::TooFewPairs {
                found: 3,
                needed: 12,
                missing: vec![],
                misplaced: vec!["3.3".into()],
            },
            CloneError::NoSkin { which: "target" },
            CloneError::Rbf {
                which: "F",
                source: RbfError::Singular,
            },
        ];
        for e in errors {
            assert_eq!(e.exit_code(), crate::exit::INPUT, "{e}");
        }
    }
}
