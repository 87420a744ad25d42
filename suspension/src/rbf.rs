//! Gaussian RBF network for the damper modelling error (controller.md section 5).
