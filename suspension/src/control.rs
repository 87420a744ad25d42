//! The ride-height control laws of controller.md (adaptive backstepping, hmpc, pi).
