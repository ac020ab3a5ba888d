//! The coils: Helmholtz pairs and N-coil rigs against closed forms and magpylib.
//!
//! One test binary per area of the core (one link instead of one per file); each module is
//! one topic.

mod field;
mod fit;
mod magpylib;
mod rig;
