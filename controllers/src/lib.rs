//! geokeep-controllers: controllers and the QP solver back-ends they run on.

pub mod qp;
