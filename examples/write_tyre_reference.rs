//! Regenerates `reference/tyre_shred_reconstructed.csv` from Table 2:
//! `cargo run --release --example write_tyre_reference`.
fn main() -> rubberdem::Result<()> {
    let csv = rubberdem::study::tyre::reconstructed_csv()?;
    rubberdem::io::write_atomic(
        std::path::Path::new("reference/tyre_shred_reconstructed.csv"),
        csv.as_bytes(),
    )
}
