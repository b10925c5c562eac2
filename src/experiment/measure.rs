//! Measurements of a gripped specimen, with the conventions stated:
//! - axial strain ε = (L − L0)/L0 with L the distance between the centres of
//!   the two grip layers;
//! - measurement-sphere stress σ = (1/V) Σ_{p in sphere} Σ_{bonds c of p}
//!   (x_c − x_p) ⊗ f_c, x_c the contact point (midpoint of the centres), f_c
//!   the bond force on p, tension positive (PFC's −(1/V)Σ… with its contact
//!   force sign). Porosity correction: V = N_in × (lattice volume per site),
//!   which is PFC's (1 − n)/ΣV_p with the lattice's exact solid fraction; the
//!   uncorrected value divides by the sphere's volume instead;
//! - grip stress: mean grip reaction / nominal cross-section D0² (and / the
//!   cross-section the particle layers occupy);
//! - eq. 2: D is the width (outermost centre to outermost centre) of a
//!   mid-length slab one conventional cell thick, ignoring particles with ≤ 2
//!   bonds; D0 the same in the reference; ν = −((D − D0)/D0)/ε;
//! - sphere strain: least-squares affine fit of the displacements of the
//!   particles in the sphere.

use crate::law::BondForces;
use crate::solver::{State, System};
use crate::specimen::Specimen;
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

/// Which particles each measurement uses, fixed in the reference state.
#[derive(Debug, Clone)]
pub struct Probes {
    pub left_grip: Vec<usize>,
    pub right_grip: Vec<usize>,
    /// Reference distance between the grip-layer centres L0 \[m\].
    pub grip_length0: f64,
    pub sphere: Vec<usize>,
    pub sphere_centre: Vector3<f64>,
    pub sphere_volume: f64,
    /// N_in × volume per site \[m³\].
    pub sphere_lattice_volume: f64,
    pub slab: Vec<usize>,
    /// Reference slab widths along y and z (centre to centre) \[m\].
    pub width0: [f64; 2],
    /// Nominal cross-section D0² of the box \[m²\].
    pub nominal_area: f64,
    /// Cross-section the particle layers occupy: (centre width + one layer
    /// spacing) along y times the same along z \[m²\].
    pub occupied_area: f64,
}

/// One set of measurements.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Measurement {
    /// Axial strain from the grips [-].
    pub strain: f64,
    /// σ_xx in the measurement sphere, porosity-corrected \[Pa\].
    pub stress_sphere_pa: f64,
    /// The same divided by the sphere's volume instead \[Pa\].
    pub stress_sphere_uncorrected_pa: f64,
    /// Mean grip reaction / D0² \[Pa\].
    pub stress_grip_pa: f64,
    /// Mean grip reaction / occupied cross-section \[Pa\].
    pub stress_grip_occupied_pa: f64,
    /// Mean grip reaction \[N\].
    pub grip_force_n: f64,
    /// (D − D0)/D0 along y and z of the mid-length slab [-].
    pub lateral_strain_y: f64,
    pub lateral_strain_z: f64,
    /// Strain fitted inside the sphere (xx, yy, zz) [-].
    pub sphere_strain: [f64; 3],
}

fn layer(specimen: &Specimen, at: f64) -> Vec<usize> {
    let tol = 0.25 * specimen.params.radius_m;
    (0..specimen.len())
        .filter(|&p| (specimen.positions[p].x - at).abs() <= tol)
        .collect()
}

impl Probes {
    pub fn new(specimen: &Specimen, sphere_diameter: f64) -> Self {
        let xs = specimen.positions.iter().map(|p| p.x);
        let xmin = xs.clone().fold(f64::INFINITY, f64::min);
        let xmax = xs.fold(f64::NEG_INFINITY, f64::max);
        let left_grip = layer(specimen, xmin);
        let right_grip = layer(specimen, xmax);
        let n = specimen.len() as f64;
        let centre = specimen.positions.iter().sum::<Vector3<f64>>() / n;
        let rad = sphere_diameter / 2.0;
        let sphere: Vec<usize> = (0..specimen.len())
            .filter(|&p| (specimen.positions[p] - centre).norm() <= rad)
            .collect();
        let counts = specimen.bond_counts();
        let half = 0.5 * specimen.params.packing.cell(specimen.params.radius_m).x;
        let slab: Vec<usize> = (0..specimen.len())
            .filter(|&p| {
                counts[p] > 2 && (specimen.positions[p].x - centre.x).abs() <= half + 1e-9 * half
            })
            .collect();
        let width = |k: usize, pts: &dyn Fn(usize) -> Vector3<f64>| -> f64 {
            let (lo, hi) = slab
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &p| {
                    (lo.min(pts(p)[k]), hi.max(pts(p)[k]))
                });
            hi - lo
        };
        let refpos = |p: usize| specimen.positions[p];
        let width0 = [width(1, &refpos), width(2, &refpos)];
        // Layer spacing along y and z: the smallest gap between distinct
        // coordinates of the slab.
        let spacing = |k: usize| {
            let mut v: Vec<f64> = slab.iter().map(|&p| specimen.positions[p][k]).collect();
            v.sort_by(f64::total_cmp);
            v.windows(2)
                .map(|w| w[1] - w[0])
                .filter(|d| *d > 1e-9 * specimen.params.radius_m)
                .fold(f64::INFINITY, f64::min)
        };
        let occupied_area = (width0[0] + spacing(1)) * (width0[1] + spacing(2));
        Probes {
            left_grip,
            right_grip,
            grip_length0: xmax - xmin,
            sphere_volume: std::f64::consts::PI / 6.0 * sphere_diameter.powi(3),
            sphere_lattice_volume: sphere.len() as f64
                * specimen
                    .params
                    .packing
                    .volume_per_site(specimen.params.radius_m),
            sphere,
            sphere_centre: centre,
            slab,
            width0,
            nominal_area: specimen.params.width_m * specimen.params.width_m,
            occupied_area,
        }
    }

    /// (D − D0)/D0 along y and z of the mid-length slab for current
    /// particle positions `current` (also used on a peer code's final state).
    pub fn lateral_strains(&self, current: &dyn Fn(usize) -> Vector3<f64>) -> [f64; 2] {
        let width = |k: usize| {
            let (lo, hi) = self
                .slab
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &p| {
                    (lo.min(current(p)[k]), hi.max(current(p)[k]))
                });
            hi - lo
        };
        [
            width(1) / self.width0[0] - 1.0,
            width(2) / self.width0[1] - 1.0,
        ]
    }

    /// Measures `state`, given the bond responses in it.
    pub fn measure<T: BondForces>(
        &self,
        system: &System,
        state: &State,
        responses: &[T],
    ) -> Measurement {
        let specimen = system.specimen;
        let mut in_sphere = vec![false; specimen.len()];
        for &p in &self.sphere {
            in_sphere[p] = true;
        }
        let mut sum = Matrix3::zeros();
        for (b, (bond, r)) in specimen.bonds.iter().zip(responses).enumerate() {
            let (i, j) = (bond.i.index(), bond.j.index());
            let branch = system.kinematics(state, b).r;
            if in_sphere[i] {
                sum += (0.5 * branch) * r.force_i().transpose();
            }
            if in_sphere[j] {
                sum += (-0.5 * branch) * r.force_j().transpose();
            }
        }
        let loads = system.particle_loads(responses);
        let right: f64 = -self.right_grip.iter().map(|&p| loads[p].0.x).sum::<f64>();
        let left: f64 = self.left_grip.iter().map(|&p| loads[p].0.x).sum::<f64>();
        self.assemble(specimen, &|p| state.u[p], sum[(0, 0)], 0.5 * (right + left))
    }

    /// The measurement from what any code can give: the displacements
    /// `u` of the probed particles (grips, slab and sphere; no other is
    /// read), Σ over the sphere's particles of their bonds' (contact point
    /// − centre)ₓ (force)ₓ [N m], and the mean grip reaction \[N\].
    pub fn assemble(
        &self,
        specimen: &Specimen,
        u: &dyn Fn(usize) -> Vector3<f64>,
        sphere_sum_xx: f64,
        force: f64,
    ) -> Measurement {
        // Grip strain from the mean axial displacement of each grip layer.
        let mean_ux =
            |set: &[usize]| set.iter().map(|&p| u(p).x).sum::<f64>() / set.len().max(1) as f64;
        let strain = (mean_ux(&self.right_grip) - mean_ux(&self.left_grip)) / self.grip_length0;
        let cur = |p: usize| specimen.positions[p] + u(p);
        let [lateral_y, lateral_z] = self.lateral_strains(&cur);
        // Affine fit u ≈ G (X − X̄) + c over the sphere.
        let m = self.sphere.len().max(1) as f64;
        let xbar = self
            .sphere
            .iter()
            .map(|&p| specimen.positions[p])
            .sum::<Vector3<f64>>()
            / m;
        let ubar = self.sphere.iter().map(|&p| u(p)).sum::<Vector3<f64>>() / m;
        let (mut a, mut bm) = (Matrix3::zeros(), Matrix3::zeros());
        for &p in &self.sphere {
            let dx = specimen.positions[p] - xbar;
            let du = u(p) - ubar;
            a += dx * dx.transpose();
            bm += du * dx.transpose();
        }
        let g = a
            .try_inverse()
            .map(|ai| bm * ai)
            .unwrap_or_else(Matrix3::zeros);
        Measurement {
            strain,
            stress_sphere_pa: sphere_sum_xx / self.sphere_lattice_volume,
            stress_sphere_uncorrected_pa: sphere_sum_xx / self.sphere_volume,
            stress_grip_pa: force / self.nominal_area,
            stress_grip_occupied_pa: force / self.occupied_area,
            grip_force_n: force,
            lateral_strain_y: lateral_y,
            lateral_strain_z: lateral_z,
            sphere_strain: [g[(0, 0)], g[(1, 1)], g[(2, 2)]],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::{self, LawParams};
    use crate::specimen::SpecimenParams;

    /// `assemble` reads the displacements of the probed particles only: a
    /// code that sends back grips, slab and sphere (the LAMMPS engine's
    /// dumps) is measured exactly as a full state is.
    #[test]
    fn assemble_reads_only_the_probed_particles() {
        let specimen = Specimen::build(&SpecimenParams {
            length_m: 4e-3,
            width_m: 4e-3,
            ..SpecimenParams::default()
        })
        .unwrap();
        let law = law::build(&LawParams::default()).unwrap();
        let system = System::new(&specimen, law.as_ref());
        let probes = Probes::new(&specimen, 2e-3);
        let mut state = State::reference(specimen.len());
        // A non-affine field: every particle moves differently.
        for (p, u) in state.u.iter_mut().enumerate() {
            let x = specimen.positions[p];
            *u = Vector3::new(
                1e-2 * x.x,
                -3e-3 * x.y + 1e-3 * x.x * x.z / 4e-3,
                2e-6 * (p % 7) as f64,
            );
        }
        let responses = system.bond_loads(&state);
        let full = probes.measure(&system, &state, &responses);
        let mut probed = vec![false; specimen.len()];
        for &p in probes
            .left_grip
            .iter()
            .chain(&probes.right_grip)
            .chain(&probes.slab)
            .chain(&probes.sphere)
        {
            probed[p] = true;
        }
        assert!(
            probed.iter().any(|p| !p),
            "the test needs unprobed particles"
        );
        let partial = probes.assemble(
            &specimen,
            &|p| {
                if probed[p] {
                    state.u[p]
                } else {
                    Vector3::repeat(f64::NAN)
                }
            },
            full.stress_sphere_pa * probes.sphere_lattice_volume,
            full.grip_force_n,
        );
        assert_eq!(partial.strain, full.strain);
        assert_eq!(partial.lateral_strain_y, full.lateral_strain_y);
        assert_eq!(partial.lateral_strain_z, full.lateral_strain_z);
        assert_eq!(partial.sphere_strain, full.sphere_strain);
        assert_eq!(
            partial.stress_grip_occupied_pa,
            full.stress_grip_occupied_pa
        );
        assert!(
            (partial.stress_sphere_pa - full.stress_sphere_pa).abs()
                <= 1e-15 * full.stress_sphere_pa.abs()
        );
    }
}
