//! The quarter-vehicle plant of plant.md (air spring, valves, MR damper, tire, road).
