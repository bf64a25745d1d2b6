//! geokeep-quantizers
