//! Canonical constructors: every node enters the graph through these.

use super::{Graph, Id, Node, Symbol};

impl Graph {
    /// A constant.
    pub fn constant(&mut self, x: f64) -> Id {
        assert!(!x.is_nan(), "NaN constant in an expression graph");
        let x = if x == 0.0 { 0.0 } else { x };
        self.intern(Node::Const(x.to_bits()))
    }

    /// The constant 0.
    pub fn zero(&mut self) -> Id {
        self.constant(0.0)
    }

    /// The constant 1.
    pub fn one(&mut self) -> Id {
        self.constant(1.0)
    }

    /// sin of a symbol node.
    pub fn sin(&mut self, x: Id) -> Id {
        let s = self.expect_symbol(x);
        self.intern(Node::Sin(s))
    }

    /// cos of a symbol node.
    pub fn cos(&mut self, x: Id) -> Id {
        let s = self.expect_symbol(x);
        self.intern(Node::Cos(s))
    }

    fn expect_symbol(&self, x: Id) -> Symbol {
        self.as_symbol(x)
            .expect("sin and cos apply to symbols only")
    }

    /// a + b.
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        self.sum(&[a, b])
    }

    /// a - b.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        let nb = self.neg(b);
        self.sum(&[a, nb])
    }

    /// -a, stored as the product (-1) a.
    pub fn neg(&mut self, a: Id) -> Id {
        let m = self.constant(-1.0);
        self.mul(m, a)
    }

    /// a * b.
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        self.product(&[a, b])
    }

    /// a / b, stored as a * (1/b).
    pub fn div(&mut self, a: Id, b: Id) -> Id {
        let r = self.recip(b);
        self.mul(a, r)
    }

    /// 1 / a.
    pub fn recip(&mut self, a: Id) -> Id {
        if let Some(c) = self.as_const(a) {
            assert!(
                c != 0.0,
                "division by the constant 0 in an expression graph"
            );
            return self.constant(1.0 / c);
        }
        if let Node::Recip(x) = self.node(a) {
            return *x;
        }
        self.intern(Node::Recip(a))
    }

    /// Splits a term into (coefficient, rest): `3 x y` gives (3, `x y`).
    fn coefficient(&mut self, t: Id) -> (f64, Option<Id>) {
        match self.node(t).clone() {
            Node::Const(bits) => (f64::from_bits(bits), None),
            Node::Product(fs) => match self.as_const(fs[0]) {
                Some(c) => {
                    let rest = if fs.len() == 2 {
                        fs[1]
                    } else {
                        self.intern(Node::Product(fs[1..].into()))
                    };
                    (c, Some(rest))
                }
                None => (1.0, Some(t)),
            },
            _ => (1.0, Some(t)),
        }
    }

    /// The sum of terms, in canonical form.
    pub fn sum(&mut self, terms: &[Id]) -> Id {
        // Flatten nested sums, then collect like terms by their non-constant part.
        let mut flat = Vec::with_capacity(terms.len());
        for &t in terms {
            match self.node(t) {
                Node::Sum(xs) => flat.extend_from_slice(xs),
                _ => flat.push(t),
            }
        }
        let mut constant = 0.0;
        let mut collected: Vec<(Id, f64)> = Vec::with_capacity(flat.len());
        for t in flat {
            match self.coefficient(t) {
                (c, None) => constant += c,
                (c, Some(base)) => match collected.iter_mut().find(|(b, _)| *b == base) {
                    Some((_, k)) => *k += c,
                    None => collected.push((base, c)),
                },
            }
        }
        self.pythagoras(&mut collected, &mut constant);
        let mut out = Vec::with_capacity(collected.len() + 1);
        if constant != 0.0 {
            out.push(self.constant(constant));
        }
        for (base, c) in collected {
            if c != 0.0 {
                let k = self.constant(c);
                out.push(self.mul(k, base));
            }
        }
        match out.len() {
            0 => self.zero(),
            1 => out[0],
            _ => {
                out.sort_unstable();
                self.intern(Node::Sum(out.into()))
            }
        }
    }

    /// `a cos^2 X + b sin^2 X = b X + (a - b) cos^2 X`: a sine squared never
    /// stands beside the same term with a cosine squared.
    fn pythagoras(&mut self, collected: &mut Vec<(Id, f64)>, constant: &mut f64) {
        let mut k = 0;
        while k < collected.len() {
            let (base, a) = collected[k];
            let factors: Vec<Id> = match self.node(base) {
                Node::Product(fs) => fs.to_vec(),
                _ => vec![base],
            };
            let mut changed = false;
            for (i, &f) in factors.iter().enumerate() {
                let Node::Cos(sym) = *self.node(f) else {
                    continue;
                };
                let Some(j) = factors[i + 1..]
                    .iter()
                    .position(|&x| x == f)
                    .map(|p| p + i + 1)
                else {
                    continue;
                };
                let Some(&sin) = self.index.get(&Node::Sin(sym)) else {
                    continue;
                };
                let rest: Vec<Id> = factors
                    .iter()
                    .enumerate()
                    .filter(|&(l, _)| l != i && l != j)
                    .map(|(_, &x)| x)
                    .collect();
                let mut with_sin = rest.clone();
                with_sin.extend([sin, sin]);
                with_sin.sort_unstable();
                let sin_base = if with_sin.len() == 1 {
                    Some(with_sin[0])
                } else {
                    self.index.get(&Node::Product(with_sin.into())).copied()
                };
                let Some(sin_base) = sin_base else { continue };
                let Some(m) = collected.iter().position(|(b, _)| *b == sin_base) else {
                    continue;
                };
                let b = collected[m].1;
                collected[k].1 = a - b;
                collected.remove(m);
                if rest.is_empty() {
                    *constant += b;
                } else {
                    let r = self.product(&rest);
                    match collected.iter_mut().find(|(x, _)| *x == r) {
                        Some((_, c)) => *c += b,
                        None => collected.push((r, b)),
                    }
                }
                changed = true;
                break;
            }
            if changed {
                collected.retain(|(_, c)| *c != 0.0);
                k = 0;
            } else {
                k += 1;
            }
        }
    }

    /// The product of factors, in canonical form.
    pub fn product(&mut self, factors: &[Id]) -> Id {
        let mut constant = 1.0;
        let mut flat = Vec::with_capacity(factors.len());
        for &f in factors {
            match self.node(f) {
                Node::Const(bits) => constant *= f64::from_bits(*bits),
                Node::Product(xs) => {
                    for &x in xs.iter() {
                        match self.as_const(x) {
                            Some(c) => constant *= c,
                            None => flat.push(x),
                        }
                    }
                }
                _ => flat.push(f),
            }
        }
        if constant == 0.0 {
            return self.zero();
        }
        // x * (1/x) = 1.
        let mut i = 0;
        while i < flat.len() {
            if let Node::Recip(x) = *self.node(flat[i]) {
                if let Some(j) = flat.iter().position(|&y| y == x) {
                    let (hi, lo) = if i > j { (i, j) } else { (j, i) };
                    flat.swap_remove(hi);
                    flat.swap_remove(lo);
                    i = 0;
                    continue;
                }
            }
            i += 1;
        }
        flat.sort_unstable();
        // k (c_1 x_1 + ... + c_m x_m + c_0) = (k c_1) x_1 + ... + k c_0: a constant factor
        // folds into a sum whose terms all carry constants, at no cost, and lets
        // like terms of different sums meet.
        if flat.len() == 1 && constant != 1.0 {
            if let Node::Sum(ts) = self.node(flat[0]).clone() {
                let weighted = ts.iter().all(|&t| match self.node(t) {
                    Node::Const(_) => true,
                    Node::Product(fs) => self.as_const(fs[0]).is_some(),
                    _ => false,
                });
                if weighted {
                    let k = self.constant(constant);
                    let scaled: Vec<Id> = ts.iter().map(|&t| self.mul(k, t)).collect();
                    return self.sum(&scaled);
                }
            }
        }
        if flat.is_empty() {
            return self.constant(constant);
        }
        if constant == 1.0 && flat.len() == 1 {
            return flat[0];
        }
        let mut out = Vec::with_capacity(flat.len() + 1);
        if constant != 1.0 {
            // The constant leads, so `coefficient` finds it first.
            out.push(self.constant(constant));
        }
        out.extend(flat);
        self.intern(Node::Product(out.into()))
    }
}
