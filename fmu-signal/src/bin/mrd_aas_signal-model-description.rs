//! Prints this FMU's modelDescription.xml (run by `harness package`).
fn main() {
    fmi2_export::print_model_description::<mrd_aas_signal::SignalFmu>();
}
