//! needlers-core's integration tests in one test crate (one link of the library), a module per
//! concept and file; the `*_support` modules hold shared scenes, generators and checks.

mod constraints_support;
mod insertion_support;
mod random_support;
mod tissue_support;

mod constraints_allocation;
mod constraints_bilateral;
mod constraints_laws;
mod constraints_random;
mod constraints_solver;
mod control_controlled;
mod control_qp;
mod insertion_behaviour;
mod insertion_forces;
mod insertion_interface;
mod insertion_interface_damping;
mod insertion_inversion;
mod insertion_motion;
mod insertion_point_responses;
mod insertion_sensitivity;
mod insertion_tangent;
mod mesh_box;
mod mesh_graded;
mod needle_banded_rows;
mod needle_centreline;
mod needle_dynamics;
mod needle_element;
mod needle_geometric;
mod needle_params;
mod needle_rigid;
mod needle_statics;
mod scene_config;
mod sparse_ordering;
mod tissue_elasticity;
mod tissue_element_forms;
mod tissue_half_solves;
mod tissue_inversion;
mod tissue_polar;
mod tissue_solve;
mod tissue_supports;
mod tissue_threads;
