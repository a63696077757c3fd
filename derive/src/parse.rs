//! A parser for the text notation of [`print::text`](crate::print::text), so
//! that tests and models can write equations as readable strings such as
//! `θ″ cos²φ + 2 G̃ (θ′ + 1) cos²φ`.

use crate::error::{Error, ParseError, Pos, Result};
use crate::expr::{Ctx, Func, Id};
use crate::number::Rational;
use num_bigint::BigInt;
use std::collections::BTreeSet;
use unicode_normalization::UnicodeNormalization;

/// Deeper nesting than this is an error, not a stack overflow.
pub const MAX_DEPTH: usize = 200;

/// How deep `d/dt(…)` may nest. Each level can multiply the size of the
/// result (the tenth derivative of `A(sin x, x y)` prints in 8 MB), so
/// deeper nesting is an error rather than a computation that does not end.
pub const MAX_DERIVATIVE_NESTING: usize = 6;

/// The highest order of derivative the notation accepts (`θ⁽²⁵⁵⁾`).
pub const MAX_ORDER: u8 = u8::MAX;

/// The most digits a number may have (integer and fractional part
/// together): far more than any physical constant needs, and as many as
/// the numbers the engine itself folds (powers of up to
/// [`Rational::MAX_POWER_BITS`](crate::Rational::MAX_POWER_BITS) = 2¹⁶ bits,
/// 19,729 digits), so that every printed expression parses back.
pub const MAX_DIGITS: usize = 20_000;

/// What names mean while parsing.
#[derive(Clone, Debug, Default)]
pub struct Env {
    /// Coordinates: functions of the independent variable.
    pub coords: BTreeSet<String>,
    /// Known parameters.
    pub params: BTreeSet<String>,
    /// The independent variable for primes; dots always mean `t`.
    pub indep: String,
    /// Whether an unknown name becomes a new parameter (for quick tests)
    /// rather than an error.
    pub permissive: bool,
    /// Named expressions that a name stands for.
    pub bindings: std::collections::BTreeMap<String, Id>,
}

impl Env {
    /// An environment in which every unknown name is a parameter.
    pub fn permissive() -> Self {
        Env {
            indep: "t".into(),
            permissive: true,
            ..Env::default()
        }
    }

    /// An environment with the given coordinates and independent variable.
    pub fn new(indep: &str, coords: &[&str], params: &[&str]) -> Self {
        Env {
            coords: coords.iter().map(|s| (*s).to_owned()).collect(),
            params: params.iter().map(|s| (*s).to_owned()).collect(),
            indep: indep.to_owned(),
            permissive: false,
            bindings: Default::default(),
        }
    }
}

/// Parses one expression.
pub fn parse(ctx: &mut Ctx, env: &Env, src: &str) -> Result<Id> {
    parse_at(ctx, env, src, Pos { line: 1, col: 1 })
}

/// Parses one expression that starts at `start` in some larger file, so
/// that errors point into that file.
pub fn parse_at(ctx: &mut Ctx, env: &Env, src: &str, start: Pos) -> Result<Id> {
    // Precomposed letters such as `Ṡ` are split into base and combining dot,
    // the form the printer writes, so that both spellings mean the same.
    // Positions still count the characters of `src` as written.
    let mut chars = Vec::with_capacity(src.len());
    let mut orig = Vec::with_capacity(src.len());
    let mut line_starts = vec![0u32];
    for (k, c) in src.chars().enumerate() {
        let k = u32::try_from(k).unwrap_or(u32::MAX);
        if c.is_ascii() {
            // ASCII is its own decomposition: most of a formula's characters.
            chars.push(c);
            orig.push(k);
        } else {
            for d in std::iter::once(c).nfd() {
                chars.push(d);
                orig.push(k);
            }
        }
        if c == '\n' {
            line_starts.push(k.saturating_add(1));
        }
    }
    let len = u32::try_from(src.chars().count()).unwrap_or(u32::MAX);
    let mut p = Parser {
        chars,
        orig,
        len,
        line_starts,
        i: 0,
        start,
        ctx,
        env,
        depth: 0,
        derivatives: 0,
    };
    p.skip_ws();
    let e = p.expr()?;
    p.skip_ws();
    if p.i < p.chars.len() {
        return Err(p.error("an operator or the end of the expression").into());
    }
    Ok(e)
}

/// The name and order of the coordinate that a derivative's name differentiates,
/// read with the parser's own marks: `Ṙ` → (`R`, 1), `θ″` → (`θ`, 2), `θ̇₁` and
/// `θ₁̇` → (`θ₁`, 1). `None` for a name that is no derivative (`θ₁`, `G̃`). The
/// name is returned in canonical decomposition (NFD), the form the parser holds.
pub fn derivative_base(name: &str) -> Option<(String, u8)> {
    derivative_parts(name).map(|(base, order, _)| (base, order))
}

/// Whether `c` is a dot of a time derivative (one, two or three dots).
fn is_dot_mark(c: char) -> bool {
    matches!(c, '\u{307}' | '\u{308}' | '\u{20db}')
}

/// [`derivative_base`], and whether the marks were dots (a rate in t) rather
/// than primes (a derivative by the independent variable).
pub(crate) fn derivative_parts(name: &str) -> Option<(String, u8, bool)> {
    let chars: Vec<char> = name.trim().nfd().collect();
    if !chars.first().copied().is_some_and(is_name_start) {
        return None;
    }
    let mut i = chars.iter().take_while(|&&c| is_name_char(c)).count();
    let mut base: String = chars[..i].iter().collect();
    let (mut order, mut dots) = (0u8, false);
    while let Some(&c) = chars.get(i) {
        let (add, dot) = match c {
            '\u{307}' => (1, true),
            '\u{308}' => (2, true),
            '\u{20db}' => (3, true),
            '′' | '\'' => (1, false),
            '″' => (2, false),
            '‴' => (3, false),
            _ => break,
        };
        order = order.saturating_add(add);
        dots |= dot;
        i += 1;
    }
    // As in `subscript_after_dots`: the subscript after the dots of `θ̇₁`
    // belongs to the name.
    if dots {
        let from = i;
        if chars.get(i).is_some_and(|c| SUBS.contains(*c)) {
            while chars.get(i).is_some_and(|c| SUBS.contains(*c)) {
                i += 1;
            }
        } else if chars.get(i) == Some(&'_') {
            while chars.get(i).copied().is_some_and(is_name_char) {
                i += 1;
            }
        }
        base.extend(&chars[from..i]);
    }
    (order > 0 && i == chars.len()).then_some((base, order, dots))
}

struct Parser<'a> {
    /// The source in canonical decomposition (NFD).
    chars: Vec<char>,
    /// For each of `chars`, the index of the character of the source it
    /// comes from.
    orig: Vec<u32>,
    /// The number of characters of the source.
    len: u32,
    /// The source character indices at which lines start.
    line_starts: Vec<u32>,
    i: usize,
    start: Pos,
    ctx: &'a mut Ctx,
    env: &'a Env,
    depth: usize,
    /// How many `d/dt(…)` enclose the cursor.
    derivatives: usize,
}

const SUPERS: &str = "⁰¹²³⁴⁵⁶⁷⁸⁹";
const SUBS: &str = "₀₁₂₃₄₅₆₇₈₉";

/// Whether a name can start with `c`: a letter, other than `∂` and `√`,
/// which are operators.
pub fn is_name_start(c: char) -> bool {
    is_alphabetic(c) && c != '∂' && c != '√'
}

/// [`char::is_alphabetic`], with the letters and symbols a model is
/// written in answered without the Unicode tables' slow search: ASCII, the
/// Greek letters, and the minus sign, primes and super- and subscript
/// digits that follow names. A test compares it with the tables at every
/// character.
fn is_alphabetic(c: char) -> bool {
    match c {
        _ if c.is_ascii() => c.is_ascii_alphabetic(),
        'α'..='ω' | 'Α'..='Ρ' | 'Σ'..='Ω' => true,
        '−' | '′' | '″' | '·' | '²' | '³' | '¹' | '⁰' | '⁴'..='⁹' | '₀'..='₉' => {
            false
        }
        _ => c.is_alphabetic(),
    }
}

/// The decimal digits `digits` over `10^shift`, exactly: in `i64` when both
/// fit (every number a model or case file is likely to hold), else in big
/// integers.
fn decimal(digits: &str, shift: usize) -> Rational {
    if digits.len() <= 18
        && shift <= 18
        && let Ok(n) = digits.parse::<i64>()
        && let Some(q) = Rational::new(n, 10i64.pow(shift as u32))
    {
        return q;
    }
    let den = BigInt::from(10).pow(shift as u32);
    Rational::from_big(digits.parse::<BigInt>().unwrap_or_default(), den)
}

/// Whether a name can go on with `c`: a letter, a digit, a subscript
/// digit, `_`, or a combining mark other than the derivative dots, which
/// end it (`θ̇` is θ differentiated).
///
/// ASCII is answered first and the subscripts by their range, since the
/// model's lint asks this of every character of a model, as the parser does
/// of every name's.
pub fn is_name_char(c: char) -> bool {
    match c {
        _ if c.is_ascii() => c.is_ascii_alphanumeric() || c == '_',
        '₀'..='₉' => true,
        '\u{300}'..='\u{36f}' => !matches!(c, '\u{307}' | '\u{308}'),
        _ => is_name_start(c),
    }
}

impl Parser<'_> {
    fn pos(&self) -> Pos {
        self.pos_at(self.i)
    }

    /// The position of `chars[i]` (or of the end of the input) in the
    /// source as written, in O(log n).
    fn pos_at(&self, i: usize) -> Pos {
        let k = self.orig.get(i).copied().unwrap_or(self.len);
        let line = self.line_starts.partition_point(|&s| s <= k) - 1;
        let col = k - self.line_starts[line];
        let sat = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
        if line == 0 {
            Pos {
                line: self.start.line,
                col: self.start.col.saturating_add(col),
            }
        } else {
            Pos {
                line: self.start.line.saturating_add(sat(line)),
                col: col.saturating_add(1),
            }
        }
    }

    /// The source text of `chars[from..self.i]`, trimmed, for messages.
    fn source(&self, from: usize) -> String {
        let s: String = self.chars[from..self.i.min(self.chars.len())]
            .iter()
            .collect();
        s.trim().nfc().collect()
    }

    /// A parse error at `at` for an engine error `e` raised while building
    /// the expression written `chars[from..self.i]`; the engine error stays
    /// available as the cause.
    fn located(&self, at: usize, from: usize, e: Error) -> Error {
        let src = self.source(from);
        let (found, expected) = match &e {
            Error::Parse(_) => return e,
            Error::DivisionByZero { .. } => (
                format!("a division by zero in `{src}`"),
                "a non-zero divisor".to_owned(),
            ),
            Error::ZeroPowZero { .. } => (
                format!("the undefined power 0⁰ in `{src}`"),
                "a non-zero base or exponent".to_owned(),
            ),
            Error::NegativeRoot { .. } => (
                format!("an even root of a negative number in `{src}`"),
                "a non-negative base".to_owned(),
            ),
            Error::Domain { func, expected, .. } => (
                format!("`{src}`, outside the domain of {func}"),
                (*expected).to_owned(),
            ),
            other => (
                format!("`{src}`, for which {other}"),
                "an expression with a value".to_owned(),
            ),
        };
        Error::Parse(ParseError {
            pos: self.pos_at(at),
            found,
            expected,
            cause: Some(Box::new(e)),
        })
    }

    fn error(&self, expected: &str) -> ParseError {
        let found = match self.chars.get(self.i) {
            None => "the end of the input".to_owned(),
            Some(c) => format!("`{c}`"),
        };
        ParseError {
            pos: self.pos(),
            found,
            expected: expected.to_owned(),
            cause: None,
        }
    }

    fn peek(&self) -> Option<char> {
        self.chars.get(self.i).copied()
    }

    fn skip_ws(&mut self) {
        while self.peek().is_some_and(char::is_whitespace) {
            self.i += 1;
        }
    }

    fn eat(&mut self, c: char) -> bool {
        self.skip_ws();
        if self.peek() == Some(c) {
            self.i += 1;
            true
        } else {
            false
        }
    }

    fn enter(&mut self) -> Result<()> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self
                .error(&format!(
                    "an expression nested at most {MAX_DEPTH} levels deep"
                ))
                .into());
        }
        Ok(())
    }

    /// Runs `f` one level deeper, unless it starts with `(`, whose
    /// expression counts the level itself: `sin x` and `sin(x)` are equally
    /// deep, so the printer's parentheses never make a parsed expression
    /// too deep to parse again.
    fn nested(&mut self, f: fn(&mut Self) -> Result<Id>) -> Result<Id> {
        self.skip_ws();
        if self.peek() == Some('(') {
            return f(self);
        }
        self.enter()?;
        let r = f(self);
        self.depth -= 1;
        r
    }

    fn expr(&mut self) -> Result<Id> {
        self.enter()?;
        let mut terms = vec![self.term()?];
        loop {
            self.skip_ws();
            match self.peek() {
                Some('+') => {
                    self.i += 1;
                    terms.push(self.term()?);
                }
                Some('-' | '−') => {
                    self.i += 1;
                    let t = self.term()?;
                    terms.push(self.ctx.neg(t));
                }
                _ => break,
            }
        }
        self.depth -= 1;
        Ok(self.ctx.add(&terms))
    }

    fn starts_primary(&self) -> bool {
        self.peek()
            .is_some_and(|c| c.is_ascii_digit() || is_name_start(c) || matches!(c, '(' | '√' | '∂'))
    }

    /// A product or quotient. Its factors are collected and multiplied
    /// once at the end: multiplying them in one at a time would re-collect
    /// and re-sort the whole product at every factor, quadratic in their
    /// number (a product of 8,000 names took 5 s to parse).
    fn term(&mut self) -> Result<Id> {
        self.skip_ws();
        let from = self.i;
        let mut factors = vec![self.unary()?];
        loop {
            self.skip_ws();
            match self.peek() {
                Some('*' | '·') => {
                    self.i += 1;
                    factors.push(self.unary()?);
                }
                Some('/') => {
                    self.i += 1;
                    self.skip_ws();
                    let at = self.i;
                    let r = self.unary()?;
                    factors.push(self.reciprocal(&factors, r, at, from)?);
                }
                _ if self.starts_primary() => factors.push(self.unary()?),
                _ => break,
            }
        }
        Ok(match factors.as_slice() {
            [one] => *one,
            _ => self.ctx.mul(&factors),
        })
    }

    /// `1/r` as the next factor of a quotient whose factors so far are
    /// `factors`; a zero divisor is the same located error as `a/0`, with
    /// the product so far as the dividend.
    fn reciprocal(&mut self, factors: &[Id], r: Id, at: usize, from: usize) -> Result<Id> {
        if self.ctx.is_zero(r) {
            let acc = self.ctx.mul(factors);
            let expr = crate::print::text_div(self.ctx, acc, r);
            return Err(self.located(at, from, Error::DivisionByZero { expr }));
        }
        self.ctx
            .pow(r, Rational::int(-1))
            .map_err(|e| self.located(at, from, e))
    }

    fn unary(&mut self) -> Result<Id> {
        self.skip_ws();
        if matches!(self.peek(), Some('-' | '−')) {
            self.i += 1;
            self.enter()?;
            let x = self.unary()?;
            self.depth -= 1;
            return Ok(self.ctx.neg(x));
        }
        self.power()
    }

    /// A superscript integer such as `²` or `¹²`, exactly, however long.
    fn superscript(&mut self) -> Option<Rational> {
        let start = self.i;
        let mut digits = String::new();
        while let Some(d) = self
            .peek()
            .and_then(|c| SUPERS.chars().position(|s| s == c))
        {
            digits.push(char::from(b'0' + d as u8));
            self.i += 1;
        }
        if self.i == start {
            return None;
        }
        let n = digits.parse::<BigInt>().unwrap_or_default();
        Some(Rational::from_big(n, 1.into()))
    }

    /// A superscript count of derivatives, at most [`MAX_ORDER`].
    fn superscript_count(&mut self) -> Result<Option<u8>> {
        let at = self.i;
        let Some(n) = self.superscript() else {
            return Ok(None);
        };
        match n.to_i64().and_then(|n| u8::try_from(n).ok()) {
            Some(n) => Ok(Some(n)),
            None => Err(ParseError {
                pos: self.pos_at(at),
                found: format!("the derivative order {n}"),
                expected: format!("an order of at most {MAX_ORDER}"),
                cause: None,
            }
            .into()),
        }
    }

    fn power(&mut self) -> Result<Id> {
        self.skip_ws();
        let from = self.i;
        let base = self.primary()?;
        if let Some(n) = self.superscript() {
            return self
                .ctx
                .pow(base, n)
                .map_err(|e| self.located(from, from, e));
        }
        self.skip_ws();
        if self.peek() == Some('^') {
            self.i += 1;
            let k = self.exponent()?;
            return self
                .ctx
                .pow(base, k)
                .map_err(|e| self.located(from, from, e));
        }
        Ok(base)
    }

    fn exponent(&mut self) -> Result<Rational> {
        self.skip_ws();
        let paren = self.eat('(');
        self.skip_ws();
        let neg = matches!(self.peek(), Some('-' | '−'));
        if neg {
            self.i += 1;
        }
        let mut k = self
            .number()?
            .ok_or_else(|| self.error("a rational exponent"))?;
        if paren && self.eat('/') {
            self.skip_ws();
            let d = self.number()?.ok_or_else(|| self.error("a denominator"))?;
            k = k
                .div(&d)
                .ok_or_else(|| self.error("a non-zero denominator"))?;
        }
        if paren && !self.eat(')') {
            return Err(self.error("`)`").into());
        }
        Ok(if neg { k.neg() } else { k })
    }

    fn number(&mut self) -> Result<Option<Rational>> {
        self.skip_ws();
        let start = self.i;
        while self.peek().is_some_and(|c| c.is_ascii_digit()) {
            self.i += 1;
        }
        if self.i == start {
            return Ok(None);
        }
        self.check_digits(start)?;
        let int_end = self.i;
        let mut frac = int_end..int_end;
        if self.peek() == Some('.')
            && self
                .chars
                .get(self.i + 1)
                .is_some_and(|c| c.is_ascii_digit())
        {
            self.i += 1;
            let fs = self.i;
            while self.peek().is_some_and(|c| c.is_ascii_digit()) {
                self.i += 1;
            }
            self.check_digits(start)?;
            frac = fs..self.i;
        }
        let (int, frac) = (&self.chars[start..int_end], &self.chars[frac]);
        // Up to 18 digits in all, the number is one 64-bit integer over a
        // power of ten, reduced once: most numbers a model or a case writes.
        if int.len() + frac.len() <= 18 {
            let n = int
                .iter()
                .chain(frac)
                .fold(0i64, |n, c| 10 * n + i64::from(*c as u8 - b'0'));
            if let Some(q) = Rational::decimal(n, frac.len() as u32) {
                return Ok(Some(q));
            }
        }
        let int: String = int.iter().collect();
        let mut value = decimal(&int, 0);
        if !frac.is_empty() {
            let frac: String = frac.iter().collect();
            value = value.add(&decimal(&frac, frac.len()));
        }
        Ok(Some(value))
    }

    /// An error when the number from `start` to the cursor has more than
    /// [`MAX_DIGITS`] digits: converting and printing a number costs the
    /// square of its length, so a million digits would take minutes.
    fn check_digits(&self, start: usize) -> Result<()> {
        let digits = self.chars[start..self.i]
            .iter()
            .filter(|c| c.is_ascii_digit())
            .count();
        if digits <= MAX_DIGITS {
            return Ok(());
        }
        Err(ParseError {
            pos: self.pos_at(start),
            found: format!("a number of {digits} digits"),
            expected: format!("a number of at most {MAX_DIGITS} digits"),
            cause: None,
        }
        .into())
    }

    fn name(&mut self) -> String {
        let start = self.i;
        while self.peek().is_some_and(is_name_char) {
            self.i += 1;
        }
        self.chars[start..self.i].iter().collect()
    }

    /// Dots (`θ̇`, `θ̈`, `θ⃛`) or primes (`θ′`, `θ″`, `θ‴`, `θ'`) after a name.
    /// An order above [`MAX_ORDER`] is an error, not a silently capped one.
    fn derivative_marks(&mut self) -> Result<(u8, bool)> {
        let start = self.i;
        let mut order = 0u32;
        let mut dots = false;
        loop {
            let (add, dot) = match self.peek() {
                Some('\u{307}') => (1, true),
                Some('\u{308}') => (2, true),
                Some('\u{20db}') => (3, true),
                Some('′' | '\'') => (1, false),
                Some('″') => (2, false),
                Some('‴') => (3, false),
                Some('⁽') => {
                    self.i += 1;
                    let n = self.superscript_count()?.unwrap_or(0);
                    if self.peek() == Some('⁾') {
                        self.i += 1;
                    }
                    order += u32::from(n);
                    self.check_order(order, start)?;
                    continue;
                }
                _ => break,
            };
            self.i += 1;
            dots |= dot;
            order += add;
            self.check_order(order, start)?;
        }
        Ok((order as u8, dots))
    }

    fn check_order(&self, order: u32, start: usize) -> Result<()> {
        if order > u32::from(MAX_ORDER) {
            return Err(ParseError {
                pos: self.pos_at(start),
                found: format!("a derivative of order {order} or more"),
                expected: format!("an order of at most {MAX_ORDER}"),
                cause: None,
            }
            .into());
        }
        Ok(())
    }

    fn primary(&mut self) -> Result<Id> {
        self.skip_ws();
        let Some(c) = self.peek() else {
            return Err(self.error("a number, a name or `(`").into());
        };
        if c == '(' {
            self.i += 1;
            let e = self.expr()?;
            if !self.eat(')') {
                return Err(self.error("`)`").into());
            }
            return Ok(e);
        }
        if c == '√' {
            let from = self.i;
            self.i += 1;
            self.skip_ws();
            let at = self.i;
            let x = self.nested(Self::power)?;
            return self.ctx.sqrt(x).map_err(|e| self.located(at, from, e));
        }
        if c == '∂' {
            return self.partial();
        }
        if c.is_ascii_digit() {
            let q = self.number()?.ok_or_else(|| self.error("a number"))?;
            return Ok(self.ctx.num(q));
        }
        if is_name_start(c) {
            let from = self.i;
            let at = self.pos();
            let name = self.name();
            if let Some(f) = Func::ALL.iter().copied().find(|f| f.name() == name) {
                return self.function(f, from);
            }
            // `d/dt(…)` is the total derivative; a parameter named `d` over
            // anything else, as in `d/2` or `exp d/N`, is a quotient.
            if name == "d" && self.peek() == Some('/') && self.chars.get(self.i + 1) == Some(&'d') {
                return self.total_derivative(at, from);
            }
            let (order, dots) = self.derivative_marks()?;
            let name = if dots {
                name + &self.subscript_after_dots()
            } else {
                name
            };
            return self.resolve(&name, order, dots, at);
        }
        Err(self.error("a number, a name or `(`").into())
    }

    /// The subscript that follows the dots of `θ̇₁` or `ẋ_tip`: the usual
    /// typography puts the dot on the letter, and the subscript still
    /// belongs to the name, so `θ̇₁` is the derivative of `θ₁` exactly as
    /// `θ₁̇` is. Nothing else can follow dots directly, so this takes no
    /// meaning away.
    fn subscript_after_dots(&mut self) -> String {
        let start = self.i;
        match self.peek() {
            Some(c) if SUBS.contains(c) => {
                while self.peek().is_some_and(|c| SUBS.contains(c)) {
                    self.i += 1;
                }
            }
            Some('_') => {
                while self.peek().is_some_and(is_name_char) {
                    self.i += 1;
                }
            }
            _ => {}
        }
        self.chars[start..self.i].iter().collect()
    }

    /// `d/dt(e)` or `d/dν(e)`: the total derivative along a variable.
    fn total_derivative(&mut self, at: Pos, from: usize) -> Result<Id> {
        self.i += 1;
        if self.peek() != Some('d') {
            return Err(self.error("`d` in `d/dt(…)`").into());
        }
        self.i += 1;
        let var = self.name();
        if var != "t" && var != self.env.indep {
            return Err(ParseError {
                pos: at,
                found: format!("`d/d{var}`"),
                // The two spellings coincide when the independent variable is t.
                expected: if self.env.indep == "t" {
                    "`d/dt`".to_owned()
                } else {
                    format!("`d/dt` or `d/d{}`", self.env.indep)
                },
                cause: None,
            }
            .into());
        }
        if self.peek() != Some('(') {
            return Err(self.error("`(` after the derivative").into());
        }
        if self.derivatives == MAX_DERIVATIVE_NESTING {
            return Err(ParseError {
                pos: self.pos_at(from),
                found: format!("d/d{var}(…) nested more than {MAX_DERIVATIVE_NESTING} deep"),
                expected: format!("at most {MAX_DERIVATIVE_NESTING} nested derivatives"),
                cause: None,
            }
            .into());
        }
        self.derivatives += 1;
        let inner = self.nested(Self::primary)?;
        self.derivatives -= 1;
        let n = self.ctx.name(&var);
        self.ctx
            .total_derivative(inner, n)
            .map_err(|e| self.located(from, from, e))
    }

    /// `sin x`, `cos²(…)`: the function's name starts at `from`.
    fn function(&mut self, f: Func, from: usize) -> Result<Id> {
        let power = self.superscript();
        self.skip_ws();
        let at = self.i;
        let arg = if self.peek() == Some('(') {
            self.primary()?
        } else {
            self.nested(Self::power)?
        };
        let v = self
            .ctx
            .func(f, arg)
            .map_err(|e| self.located(at, from, e))?;
        match power {
            Some(n) => self.ctx.pow(v, n).map_err(|e| self.located(from, from, e)),
            None => Ok(v),
        }
    }

    /// `∂A/∂S`, `∂²A/∂S²`, `∂²A/∂S∂L`, optionally followed by arguments.
    fn partial(&mut self) -> Result<Id> {
        self.i += 1;
        let _total = self.superscript();
        let at = self.pos();
        let fname = self.name();
        let Some(f) = self.ctx.find_func(&fname) else {
            return Err(ParseError {
                pos: at,
                found: format!("`{fname}`"),
                expected: "a declared function after `∂`".into(),
                cause: None,
            }
            .into());
        };
        if !self.eat('/') {
            return Err(self.error("`/` in a partial derivative").into());
        }
        let params = self.ctx.def(f).params.clone();
        let mut partials = Vec::new();
        while self.peek() == Some('∂') {
            self.i += 1;
            let at = self.pos();
            let p = self.param_name();
            let Some(idx) = params.iter().position(|q| *q == p) else {
                return Err(ParseError {
                    pos: at,
                    found: format!("`{p}`"),
                    expected: format!("a parameter of {fname}: {}", params.join(", ")),
                    cause: None,
                }
                .into());
            };
            let k = self.superscript_count()?.unwrap_or(1);
            if partials.len() + usize::from(k) > usize::from(MAX_ORDER) {
                return Err(ParseError {
                    pos: at,
                    found: format!("more than {MAX_ORDER} partial derivatives"),
                    expected: format!("at most {MAX_ORDER}"),
                    cause: None,
                }
                .into());
            }
            partials.extend(std::iter::repeat_n(idx as u8, usize::from(k)));
        }
        if partials.is_empty() {
            return Err(self.error("`∂` and a parameter name").into());
        }
        let args = self.call_args(f, at)?;
        Ok(self.ctx.apply_partial(f, &partials, &args))
    }

    /// A formal parameter's name after `∂`: a name with the dots of a rate
    /// and a subscript after them, as an abbreviation's `L̇` or `θ̇₁` prints.
    fn param_name(&mut self) -> String {
        let mut p = self.name();
        let dots = self.i;
        while self.peek().is_some_and(is_dot_mark) {
            self.i += 1;
        }
        if self.i > dots {
            p.extend(&self.chars[dots..self.i]);
            p.push_str(&self.subscript_after_dots());
        }
        p
    }

    fn call_args(&mut self, f: crate::expr::FnRef, at: Pos) -> Result<Vec<Id>> {
        let params = self.ctx.def(f).params.clone();
        if self.peek() == Some('(') {
            self.i += 1;
            let mut args = Vec::new();
            if !self.eat(')') {
                loop {
                    args.push(self.expr()?);
                    if self.eat(')') {
                        break;
                    }
                    if !self.eat(',') {
                        return Err(self.error("`,` or `)`").into());
                    }
                }
            }
            if args.len() != params.len() {
                return Err(ParseError {
                    pos: at,
                    found: format!("{} arguments", args.len()),
                    expected: format!("{} ({})", params.len(), params.join(", ")),
                    cause: None,
                }
                .into());
            }
            return Ok(args);
        }
        // The formal parameters stand for themselves; one named as a rate
        // (`L̇`, an abbreviation's) stands for that derivative.
        let mut args = Vec::with_capacity(params.len());
        for p in &params {
            let arg = match derivative_parts(p) {
                Some((base, order, dots)) => self.resolve(&base, order, dots, at)?,
                None => self.resolve(p, 0, false, at)?,
            };
            args.push(arg);
        }
        Ok(args)
    }

    fn resolve(&mut self, name: &str, order: u8, dots: bool, at: Pos) -> Result<Id> {
        if let Some(&b) = self.env.bindings.get(name) {
            if order > 0 {
                return Err(ParseError {
                    pos: at,
                    found: format!("a derivative mark on the named expression `{name}`"),
                    expected: "d/dt(…) for its derivative".into(),
                    cause: None,
                }
                .into());
            }
            return Ok(b);
        }
        if let Some(f) = self.ctx.find_func(name) {
            let mut args = self.call_args(f, at)?;
            if order == 0 {
                return Ok(self.ctx.apply(f, &args));
            }
            if self.ctx.def(f).params.len() != 1 {
                return Err(ParseError {
                    pos: at,
                    found: format!("a prime on `{name}`"),
                    expected: "`∂` notation for a function of several variables".into(),
                    cause: None,
                }
                .into());
            }
            let partials = vec![0u8; order as usize];
            let a = args.remove(0);
            return Ok(self.ctx.apply_partial(f, &partials, &[a]));
        }
        let env = self.env;
        if env.coords.contains(name) {
            let wrt = if dots { "t" } else { env.indep.as_str() };
            return Ok(self.ctx.coord(name, order, wrt));
        }
        if order > 0 {
            return Err(ParseError {
                pos: at,
                found: format!("a derivative of `{name}`"),
                expected: "a derivative of a coordinate".into(),
                cause: None,
            }
            .into());
        }
        if name == env.indep || (name == "t" && env.permissive) {
            return Ok(self.ctx.var(name));
        }
        if env.params.contains(name) || env.permissive {
            return Ok(self.ctx.param(name));
        }
        Err(ParseError {
            pos: at,
            found: format!("the unknown name `{name}`"),
            expected: "a coordinate, parameter, function or the independent variable".into(),
            cause: None,
        }
        .into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fast_alphabetic_test_agrees_with_the_unicode_tables() {
        for c in (0..=u32::from(char::MAX)).filter_map(char::from_u32) {
            assert_eq!(is_alphabetic(c), c.is_alphabetic(), "{c:?}");
        }
    }

    #[test]
    fn the_fast_name_character_test_is_the_rule_it_states() {
        for c in (0..=u32::from(char::MAX)).filter_map(char::from_u32) {
            let rule = c.is_alphabetic() && c != '∂' && c != '√'
                || c.is_ascii_digit()
                || SUBS.contains(c)
                || c == '_'
                || ('\u{300}'..='\u{36f}').contains(&c) && !matches!(c, '\u{307}' | '\u{308}');
            assert_eq!(is_name_char(c), rule, "{c:?}");
        }
    }

    /// The `i64` path of [`decimal`] gives the number the big-integer path
    /// gives, on both sides of its 18-digit limit.
    #[test]
    fn decimals_agree_with_big_integers() {
        let mut rng = crate::eval::SplitMix(3);
        for _ in 0..2000 {
            let len = 1 + (rng.next_u64() % 24) as usize;
            let digits: String = (0..len)
                .map(|_| char::from(b'0' + (rng.next_u64() % 10) as u8))
                .collect();
            let shift = (rng.next_u64() % 24) as usize;
            let big = Rational::from_big(
                digits.parse::<BigInt>().unwrap(),
                BigInt::from(10).pow(shift as u32),
            );
            assert_eq!(decimal(&digits, shift), big, "{digits} / 10^{shift}");
        }
        assert_eq!(decimal("125", 3), Rational::new(1, 8).unwrap());
    }
}
