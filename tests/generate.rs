//! The committed peer inputs are exactly what the generator writes now, and
//! the generator is deterministic.

use rubberdem::io::Experiment;
use std::path::Path;

#[test]
fn committed_peer_inputs_equal_a_fresh_generation() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let exp = Experiment::load(&root.join("examples/paper_bcc.toml")).unwrap();
    let (ln, lt, yn, yt) = rubberdem::crosscheck::generate(&exp, "paper_bcc_gripped").unwrap();
    let again = rubberdem::crosscheck::generate(&exp, "paper_bcc_gripped").unwrap();
    assert_eq!(
        (&lt, &yt),
        (&again.1, &again.3),
        "generation is not deterministic"
    );
    let committed_l = std::fs::read_to_string(root.join("lammps_inputs").join(&ln)).unwrap();
    let committed_y = std::fs::read_to_string(root.join("yade_scripts").join(&yn)).unwrap();
    assert!(committed_l == lt, "lammps_inputs/{ln} is stale: run `cargo run --release -- generate examples/paper_bcc.toml`");
    assert!(
        committed_y == yt,
        "yade_scripts/{yn} is stale: run `cargo run --release -- generate examples/paper_bcc.toml`"
    );
    // The inputs describe the paper's specimen.
    assert_eq!(lt.matches("create_atoms 1 single").count(), 5488);
    assert_eq!(yt.lines().filter(|l| l.starts_with('(')).count(), 5488);
}
