//! geokeep-experiments
