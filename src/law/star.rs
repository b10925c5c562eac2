//! Multibody terms on a particle's *star* (its bonds). Not a law: the part
//! of the bond-law interface that lets a law add forces that depend on more
//! than one bond, which a per-bond law cannot (rubber's near-incompressibility
//! is a property of volume, and a pair of spheres has no volume).
//!
//! The star's volume is LAMMPS's proxy (bpm/spring `volume/factor`):
//! V_p = Σ_{b ∋ p} L_b³, a sum over the particle's current bond lengths, with
//! J_p = V_p / V0_p. Because it depends on lengths only it is objective, and
//! the forces it produces are central: a term adds a tension τ_b = ∂U/∂L_b
//! along each bond b = (i, j), a function of L_b, L0_b and the two ends'
//! stars. The engine (`solver::System`) computes the stars, adds τ_b to the
//! bond's forces and builds the tangent: the explicit part ∂τ_b/∂L_b on the
//! bond itself and, for each particle p, the star coupling
//! Σ_{b,c ∋ p} (∂τ_b/∂V_p)(∂V_p/∂L_c) g_b g_cᵀ (g_b = ∂L_b/∂x), a rank-one
//! update over p and its neighbours (symmetric for a term with an energy).

use std::fmt::Debug;

/// One particle's star, as a term sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Star {
    /// Volume proxy Σ L_b³ of the particle's bonds now \[m³\].
    pub volume: f64,
    /// The same in the reference state \[m³\].
    pub volume0: f64,
    /// The volume of material the particle represents \[m³\]: the lattice's
    /// volume per site, in proportion V0_p / max V0 for a particle that has
    /// lost bonds at a surface.
    pub omega: f64,
}

impl Star {
    /// J_p = V_p / V0_p.
    pub fn ratio(&self) -> f64 {
        self.volume / self.volume0
    }
}

/// What a term adds to one bond: τ = ∂U/∂L (tension positive) \[N\] and its
/// partial derivatives in the bond's own length [N/m] and in the star
/// volumes of its two ends i, j [N/m³].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StarTension {
    pub tension: f64,
    pub d_length: f64,
    pub d_volume: [f64; 2],
}

/// The small-strain action of a term on a lattice whose stars are isotropic
/// (Σ n nᵀ ∝ I, true of SC, BCC, FCC and ideal HCP): an extra normal
/// stiffness on every bond and a λ-like modulus added to the stiffness
/// tensor (C_ijkl += λ δ_ij δ_kl). Used by the closed forms of `theory`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StarSmallStrain {
    /// Extra normal bond stiffness [N/m].
    pub extra_kn: f64,
    /// Added to C11, C12, C13, C22, C23, C33 \[Pa\].
    pub lambda_pa: f64,
}

/// A multibody term of a bond law on the particles' stars.
pub trait StarTerm: Send + Sync + Debug {
    /// τ on a bond of length `length` (reference `length0`) between
    /// particles whose stars are `ends` = [star of i, star of j].
    fn tension(&self, length: f64, length0: f64, ends: [&Star; 2]) -> StarTension;

    /// Energy of one particle's star \[J\], or None if the term is a force
    /// law without an energy.
    fn star_energy(&self, star: &Star) -> Option<f64>;

    /// The linearisation on a lattice of bond length `length0` with
    /// coordination `z`, volume per site `omega`, all stars alike.
    fn small_strain(&self, length0: f64, z: f64, omega: f64) -> StarSmallStrain;
}
