//! Definite integrals of polynomials in one variable.

use crate::error::{Error, Result};
use crate::expr::{Ctx, Id, Node};
use crate::number::Rational;

impl Ctx {
    /// `∫ₐᵇ e dx` for an `e` that is a polynomial in the symbol `x` whose
    /// coefficients do not contain `x`.
    pub fn integrate_poly(&mut self, e: Id, x: Id, a: Id, b: Id) -> Result<Id> {
        let not_poly = |ctx: &Ctx| Error::NotPolynomial {
            expr: crate::print::text_short(ctx, e),
            var: crate::print::text(ctx, x),
        };
        let ex = self.expand(e)?;
        let terms: Vec<Id> = match self.node(ex) {
            Node::Add(xs) => xs.to_vec(),
            _ => vec![ex],
        };
        let mut out = Vec::with_capacity(terms.len());
        for t in terms {
            let factors: Vec<Id> = match self.node(t) {
                Node::Mul(xs) => xs.to_vec(),
                _ => vec![t],
            };
            let mut k = 0i64;
            let mut rest = Vec::new();
            for f in factors {
                match self.node(f).clone() {
                    _ if f == x => k += 1,
                    Node::Pow(base, n) if base == x => {
                        k += n
                            .to_i64()
                            .filter(|n| *n >= 0)
                            .ok_or_else(|| not_poly(self))?;
                    }
                    _ => {
                        if self.contains(f, x) {
                            return Err(not_poly(self));
                        }
                        rest.push(f);
                    }
                }
            }
            // ∫ₐᵇ xᵏ dx = (bᵏ⁺¹ − aᵏ⁺¹)/(k + 1).
            let bk = self.powi(b, k + 1)?;
            let ak = self.powi(a, k + 1)?;
            let diff = self.sub(bk, ak);
            let inv = self.num(Rational::new(1, k + 1).unwrap_or(Rational::ONE));
            rest.push(diff);
            rest.push(inv);
            out.push(self.mul(&rest));
        }
        Ok(self.add(&out))
    }
}
