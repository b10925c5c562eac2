//! The committed peer inputs are exactly what the generator writes now, and
//! the generator is deterministic.

use rubberdem::io::Experiment;
use std::path::Path;

#[test]
fn committed_peer_inputs_equal_a_fresh_generation() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let exp = Experiment::load(&root.join("examples/paper_bcc.toml")).unwrap();
    let g = rubberdem::crosscheck::generate(&exp, "paper_bcc").unwrap();
    let again = rubberdem::crosscheck::generate(&exp, "paper_bcc").unwrap();
    assert_eq!(g, again, "generation is not deterministic");
    for (dir, files) in [("lammps_inputs", &g.lammps), ("yade_scripts", &g.yade)] {
        for (name, text) in files.iter() {
            let committed = std::fs::read_to_string(root.join(dir).join(name))
                .unwrap_or_else(|_| panic!("{dir}/{name} is missing: run `cargo run --release -- generate examples/paper_bcc.toml`"));
            assert!(
                &committed == text,
                "{dir}/{name} is stale: run `cargo run --release -- generate examples/paper_bcc.toml`"
            );
        }
    }
    let (lt, yt) = (&g.lammps[0].1, &g.yade[0].1);
    // The inputs describe the paper's specimen.
    assert_eq!(lt.matches("create_atoms 1 single").count(), 5488);
    assert_eq!(yt.lines().filter(|l| l.starts_with('(')).count(), 5488);
    // The periodic inputs: a periodic box of the same lattice (4 BCC cells
    // per edge: 128 sites) and its four strain states.
    let (lp, yp) = (&g.lammps[1].1, &g.yade[1].1);
    assert!(lp.contains("boundary p p p") && yp.contains("O.periodic=True"));
    assert_eq!(lp.matches("create_atoms 1 single").count(), 128);
    assert_eq!(lp.matches("print \"periodic,").count(), 4);
    assert!(yp.contains(rubberdem::peers::RESULT_HEADER));
}
