//! How to clone: the interpolant, its metric, its support and how motion is read off G.

/// How distances between points are measured for the RBFs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Distance {
    Euclidean,
    /// Along the skin (fast marching from each feature point), so upper and lower lip,
    /// upper and lower eyelid do not mix.
    Surface,
}

/// Which radial function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolator {
    Wu,
    Wendland,
    Multiquadric,
    Cubic,
    /// Weighted cubic B-spline free-form deformation (see `bspline.rs`); always Euclidean.
    Bspline,
}

/// How the source's motion at a corresponding point becomes the target's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// The source's motion per source FAPU is the target's per target FAPU, turned from the
    /// source's head frame to the target's (`fit_head_frames.rs`): the FAPU
    /// scale it, as MPEG-4 means them to, and G's local stretch does not. On other people
    /// (the ten Surrey and six ICT identities of `faplay bench clone`, whose truth is the same
    /// expression delta on another face) G's Jacobian, bent between feature points that differ
    /// by identity, was most of the error: median 9.0–13.9 % → 3.0–4.9 % on Surrey, 2.1–3.8 %
    /// → 0.8–1.9 % on ICT's identities (issue 15; docs/cloning.md). G at the least-squares
    /// affine limit (a ridge of 10⁴) still left Surrey at 3.7–13.3 %.
    Transported,
    /// G(displaced) − G(undisplaced): unbiased; follows G's local stretch, which is the truth
    /// of a warped head.
    Difference,
    /// G(displaced) − target vertex: the paper's literal formula.
    Literal,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloneOptions {
    pub interpolator: Interpolator,
    pub distance: Distance,
    /// Support radius of Wu and Wendland as a fraction of each head's feature-point extent
    /// (the diagonal of their bounding box); also the cutoff of surface distances.
    pub support: f32,
    pub motion: Motion,
    /// Smooth the cloned skin tables where they are rougher than the source's at the
    /// corresponding places (`smooth_jumps.rs`); off, with `unfold` off too, reproduces the
    /// paper's steps alone.
    pub smooth_jumps: bool,
    /// Take out the folds cloning adds: where the cloned skin table turns triangles over at
    /// about the bench's amplitude and the source does not fold there, smooth it locally as far
    /// as that takes folds out (`smooth_jumps.rs`, `geometry::unfold_displacement`); off keeps
    /// every fold.
    pub unfold: bool,
    /// Fit the source face onto the target's by non-rigid ICP and take each target vertex's
    /// source point from the fit (`correspond_by_fit.rs`), instead of F then closest point.
    pub fit_surface: bool,
    /// Ridge on the diagonal of the RBF systems of F and G (G only where the motion goes
    /// through it, [`Motion::Difference`] and [`Motion::Literal`]), in units of the kernel matrix's
    /// mean entry (default 0.03): 0 interpolates the feature points exactly, as the paper does;
    /// above 0 the mappings fit them in the least-squares sense of a smoothing spline (Wahba
    /// 1990, ch. 1), so points a little off (landmarks) or a few misplaced ones (placed
    /// automatically) cannot fold the face around them.
    pub smoothing: f32,
}

/// The defaults are what `faplay bench clone` measured best: Wendland + Euclidean with support
/// 1.0 has the lowest mean of the six cases' median errors (7.5 %; Wu 7.9 %, r³ 8.0 %,
/// multiquadric 9.2 %, B-spline 17 %, every RBF worse with surface distance) with bleed under
/// 1 % on Song and ICT; supports 0.5 and 2.0 differ by < 0.2 points (README, Cloning).
/// Re-measured over 19 cases with the ICT identities and ten Surrey ones: still the lowest
/// mean of the medians (8.7 %; `fit_surface` 11.2 %; later, with the mappings smoothed, 7.1 %
/// against the B-spline's 8.4 % once it became a smoothing spline too, `bspline.rs`), so the
/// fitted correspondence stays off
/// (docs/cloning.md, "Other people"). Through G, smoothing 0.03 lowered every case's median
/// (mean of the 19 from 0.087 to 0.071) and makes cloning far less sensitive to where the points are: on the
/// six ICT identities, points moved 1 % of ES0 cost 3.9-5.5 % instead of 11-16 %, and lid
/// points from landmark midpoints stay within 1.2× of vertex-exact ones (docs/cloning.md,
/// "Smoothing the mappings"). [`Motion::Transported`] (2026-12-23) takes the mean of the 19
/// case medians from 7.1 to 4.1 % and Song → ICT-FaceKit's flipped triangles over the tear
/// poses from 1568 to 908, though the three warped heads, whose truth is G's stretch by
/// construction, rise from 1.3–2.5 % to 9.5–14.0 % ([`Motion::Difference`] keeps them).
/// `unfold` (2026-12-23) meets issue 16's per-FAP tear goal on all 52 poses of ICT's seven
/// heads (32–34 before) and 50–51 of Surrey's (28–36), 908 → 26 flipped triangles on
/// ICT-FaceKit, at the fidelity cost docs/cloning.md "Folds taken out" measures.
impl Default for CloneOptions {
    fn default() -> Self {
        CloneOptions {
            interpolator: Interpolator::Wendland,
            distance: Distance::Euclidean,
            support: 1.0,
            motion: Motion::Transported,
            smooth_jumps: true,
            unfold: true,
            fit_surface: false,
            smoothing: 0.03,
        }
    }
}
