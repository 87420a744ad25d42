//! FMU adapter (to be written).
