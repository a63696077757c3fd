//! Lagrange's equations of the second kind.

use crate::error::Result;
use crate::expr::{Ctx, Id, Name};

impl Ctx {
    /// For each coordinate `qᵢ` (a function of `indep`) the expression
    /// `d/dt ∂L/∂q̇ᵢ − ∂L/∂qᵢ − Qᵢ` with `L = T − V`, which vanishes along
    /// motions.
    ///
    /// The paper's (1.5) writes `d/dt ∂T/∂q̇ᵢ`, which is the same only while
    /// `V` does not depend on the velocities. A model's potential may (the
    /// `−q v·A` of a charge in a magnetic field), so the momentum takes
    /// `∂V/∂q̇ᵢ` too wherever it is not identically zero; where it is, the
    /// equation is built exactly as (1.5) writes it.
    pub fn lagrange_equations(
        &mut self,
        t: Id,
        v: Id,
        coords: &[Name],
        indep: Name,
        forces: &[Id],
    ) -> Result<Vec<Id>> {
        let lag = self.sub(t, v);
        let mut out = Vec::with_capacity(coords.len());
        for (i, &q) in coords.iter().enumerate() {
            let qd = self.coord_n(q, 1, indep);
            let q0 = self.coord_n(q, 0, indep);
            let mut p = self.diff(t, qd)?;
            let pv = self.diff(v, qd)?;
            if !self.is_zero(pv) {
                p = self.sub(p, pv);
            }
            let dp = self.total_derivative(p, indep)?;
            let dl = self.diff(lag, q0)?;
            let mut e = self.sub(dp, dl);
            if let Some(&f) = forces.get(i) {
                e = self.sub(e, f);
            }
            out.push(e);
        }
        Ok(out)
    }

    /// The Jacobi (energy) integral `Σ q̇ᵢ ∂L/∂q̇ᵢ − L` of a Lagrangian that
    /// does not depend on `indep` explicitly.
    pub fn jacobi_integral(&mut self, lagrangian: Id, coords: &[Name], indep: Name) -> Result<Id> {
        let mut terms = Vec::with_capacity(coords.len() + 1);
        for &q in coords {
            let qd = self.coord_n(q, 1, indep);
            let p = self.diff(lagrangian, qd)?;
            terms.push(self.mul(&[qd, p]));
        }
        let nl = self.neg(lagrangian);
        terms.push(nl);
        Ok(self.add(&terms))
    }
}
