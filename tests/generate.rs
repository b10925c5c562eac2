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
    // g.lammps: gripped script, its data file, periodic script, its data.
    let (lt, ld, yt) = (&g.lammps[0].1, &g.lammps[1].1, &g.yade[0].1);
    let atom_lines = |data: &str| {
        data.lines()
            .skip_while(|l| !l.starts_with("Atoms"))
            .skip(1)
            .filter(|l| !l.trim().is_empty())
            .count()
    };
    // The inputs describe the paper's specimen: every sphere in the data
    // file, none in the script, which has no per-atom command at all.
    assert_eq!(atom_lines(ld), 5488);
    assert!(ld.contains("5488 atoms"));
    assert!(lt.contains(&format!("read_data {}", g.lammps[1].0)));
    assert!(
        !lt.contains("create_atoms")
            && !lt
                .lines()
                .any(|l| l.starts_with("group") && l.contains(" id ")),
        "{lt}"
    );
    assert!(lt.len() < 5_000, "the script grows with the specimen");
    assert_eq!(yt.lines().filter(|l| l.starts_with('(')).count(), 5488);
    // YADE runs the same load path, state by state.
    let path = exp.test.load_path();
    let listed = yt
        .lines()
        .find_map(|l| l.strip_prefix("strains=["))
        .expect("the YADE script lists its strains");
    assert_eq!(listed.trim_end_matches(']').split(',').count(), path.len());
    // The gripped script runs the test's whole load path (two states),
    // one dump of the measured particles each.
    assert_eq!(
        lt.matches("write_dump measured").count(),
        exp.test.load_path().len()
    );
    // The periodic inputs: a periodic box of the same lattice (4 BCC cells
    // per edge: 128 sites) and its four strain states.
    let (lp, lpd, yp) = (&g.lammps[2].1, &g.lammps[3].1, &g.yade[1].1);
    assert!(lp.contains("boundary p p p") && yp.contains("O.periodic=True"));
    assert_eq!(atom_lines(lpd), 128);
    assert!(lpd.contains("xy xz yz"));
    assert_eq!(lp.matches("print \"periodic,").count(), 4);
    assert!(yp.contains(rubberdem::peers::RESULT_HEADER));
}
