//! General mesh geometry: axis-to-axis turns, fitting (spheres, similarities, non-rigid ICP), connectivity, closed surfaces, hidden backs (from anywhere or from known eyes), curvature, normals, unfolding displacement fields, surface distances, parallel maps.
mod axis_turns;
mod closed_surface;
mod connected_components;
mod edge_paths;
mod fast_marching;
mod fit_nonrigid_icp;
mod fit_similarity;
mod fit_sphere;
mod hidden_backs;
mod hidden_backs_from_eyes;
mod par_map;
mod tear_metrics;
mod umbrella_curvature;
mod unfold_displacement;
mod vertex_normals;

pub use axis_turns::{axis_turns, nearest_axis_turn};
pub use closed_surface::is_closed_outward;
pub use connected_components::connected_components;
pub use edge_paths::EdgeGraph;
pub use fast_marching::FastMarching;
pub use fit_nonrigid_icp::{
    LandmarkPair, NicpError, NicpFit, NicpOptions, NicpStage, fit_nonrigid_icp,
};
pub use fit_similarity::fit_similarity;
pub use fit_sphere::fit_sphere;
pub use hidden_backs::hidden_backs;
pub use hidden_backs_from_eyes::{hidden_backs_from_eyes, hidden_fronts_from_eyes};
pub use par_map::{par_map, par_map_tasks};
pub use tear_metrics::{
    TearMetrics, border_edges, edge_strains, flipped_triangles, mesh_edges, nearest_rank,
    tear_metrics, tear_metrics_except, turns_over, vertex_strain,
};
pub use umbrella_curvature::umbrella_curvature;
pub use unfold_displacement::{Unfolded, unfold_displacement};
pub use vertex_normals::vertex_normals;
