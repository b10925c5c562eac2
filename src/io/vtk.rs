//! VTK output for ParaView: one PolyData file (.vtp, ASCII XML) per step —
//! spheres as points with displacement, rotation vector and radius, bonds
//! as lines with their normal force and shear force magnitude — and a .pvd
//! collection that makes them a time series. A small writer of our own:
//! the format needs a few dozen lines and no dependency.

use crate::law::BondForces;
use crate::solver::{State, System};
use std::fmt::Write;

/// The .vtp document of one state.
pub fn polydata<T: BondForces>(system: &System, state: &State, responses: &[T]) -> String {
    let s = system.specimen;
    let n = s.len();
    let mut out = String::new();
    let _ = writeln!(out, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        out,
        "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">"
    );
    let _ = writeln!(
        out,
        "<PolyData><Piece NumberOfPoints=\"{n}\" NumberOfLines=\"{}\">",
        s.bonds.len()
    );
    let vec3 = |out: &mut String, name: &str, f: &dyn Fn(usize) -> [f64; 3], count: usize| {
        let _ = writeln!(out, "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"ascii\">");
        for p in 0..count {
            let v = f(p);
            let _ = writeln!(out, "{:e} {:e} {:e}", v[0], v[1], v[2]);
        }
        let _ = writeln!(out, "</DataArray>");
    };
    let _ = writeln!(out, "<Points>");
    vec3(
        &mut out,
        "position",
        &|p| (s.positions[p] + state.u[p]).into(),
        n,
    );
    let _ = writeln!(out, "</Points>");
    let _ = writeln!(out, "<PointData Vectors=\"displacement\">");
    vec3(&mut out, "displacement", &|p| state.u[p].into(), n);
    vec3(
        &mut out,
        "rotation",
        &|p| state.q[p].scaled_axis().into(),
        n,
    );
    let _ = writeln!(
        out,
        "<DataArray type=\"Float64\" Name=\"radius\" format=\"ascii\">"
    );
    let _ = writeln!(out, "{}", vec![format!("{:e}", s.radius()); n].join(" "));
    let _ = writeln!(out, "</DataArray></PointData>");
    let _ = writeln!(out, "<CellData Scalars=\"normal_force_n\">");
    let _ = writeln!(
        out,
        "<DataArray type=\"Float64\" Name=\"normal_force_n\" format=\"ascii\">"
    );
    let mut shear = Vec::with_capacity(s.bonds.len());
    for (b, r) in responses.iter().enumerate() {
        let dir = system.kinematics(state, b).r.normalize();
        // Force on j; tension positive (pulls j towards i).
        let f = r.force_j();
        let fn_ = -f.dot(&dir);
        shear.push((f + fn_ * dir).norm());
        let _ = write!(out, "{fn_:e} ");
    }
    let _ = writeln!(out, "\n</DataArray>");
    let _ = writeln!(
        out,
        "<DataArray type=\"Float64\" Name=\"shear_force_n\" format=\"ascii\">"
    );
    let _ = writeln!(
        out,
        "{}",
        shear
            .iter()
            .map(|v| format!("{v:e}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    let _ = writeln!(out, "</DataArray></CellData>");
    let _ = writeln!(
        out,
        "<Lines><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
    );
    for b in &s.bonds {
        let _ = write!(out, "{} {} ", b.i.index(), b.j.index());
    }
    let _ = writeln!(
        out,
        "\n</DataArray><DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">"
    );
    for k in 0..s.bonds.len() {
        let _ = write!(out, "{} ", 2 * (k + 1));
    }
    let _ = writeln!(out, "\n</DataArray></Lines>");
    let _ = writeln!(out, "</Piece></PolyData></VTKFile>");
    out
}

/// The .pvd collection of `(time, file name)` pairs.
pub fn collection(entries: &[(f64, String)]) -> String {
    let mut out = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
    );
    for (t, f) in entries {
        let _ = writeln!(out, "<DataSet timestep=\"{t:e}\" part=\"0\" file=\"{f}\"/>");
    }
    out + "</Collection>\n</VTKFile>\n"
}
