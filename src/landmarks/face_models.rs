//! The two MediaPipe models (`assets/models/`), run with tract: BlazeFace short range finds a
//! face in a 128×128 picture, Face Mesh places 468 landmarks in a 192×192 crop.

use glam::Vec2;
use std::sync::Arc;
use tract_onnx::prelude::*;

const DETECTOR_ONNX: &[u8] = include_bytes!("../../assets/models/face_detector.onnx");
const LANDMARK_ONNX: &[u8] = include_bytes!("../../assets/models/face_landmark.onnx");

/// Detector input side (pixels).
pub const DETECTOR_SIZE: usize = 128;
/// Landmark model input side (pixels).
pub const LANDMARK_SIZE: usize = 192;

type Plan = Arc<TypedRunnableModel>;

/// Both models, loaded and optimised once.
pub struct FaceModels {
    detector: Plan,
    landmarks: Plan,
    anchors: Vec<Vec2>,
}

#[derive(Debug, thiserror::Error)]
#[error("the face models ({model}) failed: {message}")]
pub struct ModelError {
    pub model: &'static str,
    pub message: String,
}

impl crate::exit::ExitCode for ModelError {
    /// The bundled files load in every test, so a failure here is the input the models were
    /// given (a picture they cannot digest), not the program.
    fn exit_code(&self) -> i32 {
        crate::exit::INPUT
    }
}

/// A face the detector found, in pixels of its 128×128 input.
#[derive(Debug, Clone, Copy)]
pub struct Detection {
    /// Probability the box holds a face.
    pub score: f32,
    pub center: Vec2,
    /// Box width and height.
    pub size: Vec2,
    /// The eyes' keypoints (the first two of BlazeFace's six).
    pub eyes: [Vec2; 2],
}

/// 468 landmarks in pixels of the 192×192 crop (x right, y down; z is relative depth in the
/// same scale, not used) and the model's face-presence probability.
#[derive(Debug, Clone)]
pub struct Landmarks {
    pub points: Vec<Vec2>,
    pub presence: f32,
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x.clamp(-80.0, 80.0)).exp())
}

fn load(bytes: &[u8], model: &'static str) -> Result<Plan, ModelError> {
    let err = |e: TractError| ModelError {
        model,
        message: format!("{e:#}"),
    };
    tract_onnx::onnx()
        .model_for_read(&mut std::io::Cursor::new(bytes))
        .map_err(err)?
        .into_optimized()
        .map_err(err)?
        .into_runnable()
        .map_err(err)
}

/// NCHW tensor of a row-major RGB picture, each channel mapped by `scale`.
fn nchw(rgb: &[[f32; 3]], size: usize, scale: impl Fn(f32) -> f32) -> Tensor {
    let mut data = vec![0f32; 3 * size * size];
    for (i, p) in rgb.iter().enumerate() {
        for c in 0..3 {
            data[c * size * size + i] = scale(p[c]);
        }
    }
    // Same length by construction: 3 × size² values for a [1, 3, size, size] shape.
    Tensor::from_shape(&[1, 3, size, size], &data).expect("shape matches the data")
}

fn run(plan: &Plan, input: Tensor, model: &'static str) -> Result<Vec<Vec<f32>>, ModelError> {
    let err = |e: TractError| ModelError {
        model,
        message: format!("{e:#}"),
    };
    let out = plan.run(tvec!(input.into())).map_err(err)?;
    out.iter()
        .map(|t| {
            Ok(t.to_plain_array_view::<f32>()
                .map_err(err)?
                .iter()
                .copied()
                .collect())
        })
        .collect()
}

impl FaceModels {
    /// Parses and optimises the bundled ONNX files (a few hundred milliseconds).
    pub fn load() -> Result<FaceModels, ModelError> {
        Ok(FaceModels {
            detector: load(DETECTOR_ONNX, "face_detector.onnx")?,
            landmarks: load(LANDMARK_ONNX, "face_landmark.onnx")?,
            anchors: blazeface_anchors(),
        })
    }

    /// The best face in a 128×128 RGB picture (row-major from the top, [0, 1]), if any box
    /// scores above `min_score`.
    pub fn detect(
        &self,
        rgb: &[[f32; 3]],
        min_score: f32,
    ) -> Result<Option<Detection>, ModelError> {
        // MediaPipe's BlazeFace takes RGB in [-1, 1].
        let out = run(
            &self.detector,
            nchw(rgb, DETECTOR_SIZE, |v| v * 2.0 - 1.0),
            "face_detector.onnx",
        )?;
        let (boxes, scores) = (&out[0], &out[1]);
        let s = DETECTOR_SIZE as f32;
        let best = (0..self.anchors.len())
            .map(|i| (i, sigmoid(scores[i])))
            .filter(|(_, p)| *p >= min_score)
            .max_by(|a, b| a.1.total_cmp(&b.1));
        Ok(best.map(|(i, score)| {
            // Regressors are offsets in input pixels from the anchor centre
            // (MediaPipe face_detection_short_range.pbtxt: x/y/w/h_scale 128).
            let r = &boxes[i * 16..i * 16 + 16];
            let a = self.anchors[i] * s;
            Detection {
                score,
                center: a + Vec2::new(r[0], r[1]),
                size: Vec2::new(r[2], r[3]),
                eyes: [a + Vec2::new(r[4], r[5]), a + Vec2::new(r[6], r[7])],
            }
        }))
    }

    /// Landmarks of the face in a 192×192 RGB crop ([0, 1]).
    pub fn landmarks(&self, rgb: &[[f32; 3]]) -> Result<Landmarks, ModelError> {
        let out = run(
            &self.landmarks,
            nchw(rgb, LANDMARK_SIZE, |v| v),
            "face_landmark.onnx",
        )?;
        let points = out[0]
            .chunks_exact(3)
            .map(|c| Vec2::new(c[0], c[1]))
            .collect();
        Ok(Landmarks {
            points,
            presence: sigmoid(out[1][0]),
        })
    }
}

/// BlazeFace short range's 896 anchor centres, in [0, 1] of the input: strides 8, 16, 16, 16
/// with two anchors per cell each, the three 16s sharing one 8×8 grid (MediaPipe
/// `face_detection_short_range.pbtxt`, SsdAnchorsCalculator: num_layers 4, strides
/// [8, 16, 16, 16], fixed_anchor_size, anchor_offset 0.5): 16·16·2 + 8·8·6 = 896.
fn blazeface_anchors() -> Vec<Vec2> {
    let mut anchors = Vec::with_capacity(896);
    for (grid, per_cell) in [(16usize, 2usize), (8, 6)] {
        for y in 0..grid {
            for x in 0..grid {
                for _ in 0..per_cell {
                    anchors.push(Vec2::new(
                        (x as f32 + 0.5) / grid as f32,
                        (y as f32 + 0.5) / grid as f32,
                    ));
                }
            }
        }
    }
    anchors
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn there_are_as_many_anchors_as_detector_outputs() {
        assert_eq!(blazeface_anchors().len(), 896);
    }
}
