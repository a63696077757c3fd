// A simple pendulum: T = m l² θ̇²/2, V = −m g l cos θ.
use tethys_derive::{Ctx, Env, parse, text};

fn main() -> Result<(), tethys_derive::Error> {
    let mut ctx = Ctx::new();
    let env = Env::new("t", &["θ"], &["m", "g", "l"]);
    let t = parse(&mut ctx, &env, "m l² θ̇²/2")?;
    let v = parse(&mut ctx, &env, "−m g l cos θ")?;
    let theta = ctx.name("θ");
    let time = ctx.name("t");
    let eqs = ctx.lagrange_equations(t, v, &[theta], time, &[])?;
    let eq = ctx.simplify(eqs[0])?;
    assert_eq!(text(&ctx, eq), "g l m sin θ + m θ\u{308} l²");
    Ok(())
}
