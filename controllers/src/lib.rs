//! geokeep-controllers
