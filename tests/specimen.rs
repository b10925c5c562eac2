//! Specimen geometry and the zero-energy modes of a free specimen, counted
//! from the stiffness and against their derivation.

use nalgebra::DMatrix;
use rubberdem::law::{self, LawParams};
use rubberdem::solver::{State, System};
use rubberdem::specimen::{bonds, Packing, Specimen, SpecimenParams};

mod common;

#[test]
fn paper_specimen_has_5488_spheres() {
    let s = Specimen::build(&SpecimenParams::default()).unwrap();
    assert_eq!(s.len(), 5488);
    // 14³ cells: interior sites have 8 bonds; the count of bonds follows from
    // the two simple-cubic sub-lattices of 14³ sites each: a body site (i+½)
    // bonds to the corner sites i, i+1 that exist in each direction, 2·2·2
    // for i < 13 and 1 for i = 13 per direction: (13·2 + 1)³ = 27³.
    assert_eq!(s.bonds.len(), 27usize.pow(3));
    assert!((s.coordination() - 2.0 * 19683.0 / 5488.0).abs() < 1e-12);
}

#[test]
fn cell_grid_finds_the_same_bonds_as_brute_force() {
    for packing in Packing::ALL {
        for overlap in [0.0, 0.05, 0.15] {
            let sp = SpecimenParams {
                packing,
                length_m: 4e-3,
                width_m: 3e-3,
                overlap,
                ..SpecimenParams::default()
            };
            let s = Specimen::build(&sp).unwrap();
            let cut = sp.cutoff();
            let mut brute = 0;
            for i in 0..s.len() {
                for j in i + 1..s.len() {
                    if (s.positions[j] - s.positions[i]).norm() <= cut {
                        brute += 1;
                    }
                }
            }
            assert_eq!(s.bonds.len(), brute, "{packing} overlap {overlap}");
            assert_eq!(bonds::detect(&s.positions, cut), s.bonds);
        }
    }
}

#[test]
fn bcc_second_neighbours_bond_at_13_4_percent_overlap() {
    // Second neighbours of BCC sit at a = (2/√3)·2R: they touch once the
    // radius has grown by 2/√3, i.e. overlap 1 − √3/2 = 13.40 %.
    let threshold = 1.0 - 3f64.sqrt() / 2.0;
    let coord = |overlap: f64| {
        let sp = SpecimenParams {
            overlap,
            ..SpecimenParams::default()
        };
        Specimen::build_periodic(&sp, 2).unwrap().coordination()
    };
    assert_eq!(coord(threshold - 1e-4), 8.0);
    assert_eq!(coord(threshold + 1e-4), 14.0);
}

/// Number of zero eigenvalues of the free specimen's stiffness.
fn zero_modes(packing: Packing, size: f64) -> (usize, Specimen) {
    let s = common::cube(packing, size);
    let law = law::build(&LawParams::default()).unwrap();
    let sys = System::new(&s, law.as_ref());
    let resp = sys.responses(&State::reference(s.len()), true);
    let n = s.len();
    let ell = s.radius();
    let mut k = DMatrix::<f64>::zeros(6 * n, 6 * n);
    for (b, r) in s.bonds.iter().zip(&resp) {
        let idx: Vec<usize> = (0..6)
            .map(|a| 6 * b.i.index() + a)
            .chain((0..6).map(|a| 6 * b.j.index() + a))
            .collect();
        for x in 0..12 {
            for y in 0..12 {
                let sx = if x % 6 < 3 { 1.0 } else { 1.0 / ell };
                let sy = if y % 6 < 3 { 1.0 } else { 1.0 / ell };
                k[(idx[x], idx[y])] += r.hess[(x, y)] * sx * sy;
            }
        }
    }
    let ev = k.symmetric_eigen().eigenvalues;
    let max = ev.iter().cloned().fold(0.0, f64::max);
    (ev.iter().filter(|v| v.abs() < 1e-9 * max).count(), s)
}

#[test]
fn close_packed_specimens_have_only_the_six_rigid_modes() {
    for packing in [Packing::Fcc, Packing::Hcp] {
        let (z, s) = zero_modes(packing, 3.0e-3);
        assert!(s.bond_counts().iter().all(|&c| c >= 3));
        assert_eq!(z, 6, "{packing}");
    }
}

#[test]
fn bcc_zero_modes_are_rigid_gear_radial_and_hinges() {
    // 6 rigid + 3 uniform gear modes (θ = ±ω on the two sub-lattices) + 1
    // radial one (θ_i = ±λ X_i) + 3 per particle with one bond (twist and
    // two hinges) + 1 per particle with two bonds (rotation about r1 − r2
    // with a translation along r1 × r2).
    for size in [3.0e-3, 4.0e-3] {
        let (z, s) = zero_modes(Packing::Bcc, size);
        let counts = s.bond_counts();
        let n1 = counts.iter().filter(|&&c| c == 1).count();
        let n2 = counts.iter().filter(|&&c| c == 2).count();
        assert!(n1 > 0 && n2 > 0);
        assert_eq!(z, 10 + 3 * n1 + n2, "size {size}: n1 {n1}, n2 {n2}");
    }
}

#[test]
fn sc_zero_modes_are_rigid_plus_one_rotation_field_per_layer() {
    // With u = 0 the shear of an x-bond vanishes iff θ_y, θ_z of its ends
    // are opposite, so θ_x(i, j, k) = (−1)^(j+k) g(i): one free function per
    // x-layer, likewise for y and z; plus the 6 rigid modes. Every SC
    // particle of a box has ≥ 3 bonds, so no hinges.
    let (z, s) = zero_modes(Packing::Sc, 3.0e-3);
    let layers = |k: usize| {
        let mut v: Vec<i64> = s
            .positions
            .iter()
            .map(|p| (p[k] * 1e7).round() as i64)
            .collect();
        v.sort();
        v.dedup();
        v.len()
    };
    assert_eq!(z, 6 + layers(0) + layers(1) + layers(2));
}
