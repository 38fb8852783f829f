//! Joint rates from the platform twist, J_a and J_b (10), Tp (13), G (11), Tp_dot (14).

use wmr_model::{Joint, JointKind};

use crate::expr::{Graph, Id, Mat, TimeDerivative};
use crate::vehicle::{Vehicle, WheelUnit};

/// The run-time check before the one division: |det P_a| against the product of its row norms.
#[derive(Debug, Clone, Copy)]
pub struct Pivot {
    /// det P_a, where P_a maps t_a to theta_dot_a (Tp = P_a^-1).
    pub det: Id,
    /// The product of the squared row norms of P_a (Hadamard: det^2 <= scale_sq).
    pub scale_sq: Id,
    /// 1 / det P_a: the one division, computed only after the check.
    pub recip: Id,
}

/// One unit's angle: cos psi_i and sin psi_i.
#[derive(Debug, Clone, Copy)]
pub struct Trig {
    pub c: Id,
    pub s: Id,
}

/// The kinematic expressions the twists and the dynamics build on.
pub struct Kinematics {
    pub psi: Vec<Id>,
    pub rates: [Id; 3],
    pub trig: Vec<Trig>,
    pub independent: [Joint; 3],
    pub pivot: Pivot,
    /// Tp entries as bound symbols.
    pub tp: Mat,
    pub tp_dot: Mat,
    /// t_a = [w, v_Cx, v_Cy] as bound symbols.
    pub t_a: [Id; 3],
    /// Per unit: theta_dot_i and Omega_i = w + psi_dot_i (bound symbols or rates).
    pub roll: Vec<Id>,
    pub omega: Vec<Id>,
    /// Per unit: psi_dot_i.
    pub psi_dot: Vec<Id>,
    /// Z: rows t_a (identity), then per unit the rows of theta_dot_i and Omega_i in t_a.
    pub z_map: Mat,
    /// E = Z Tp: the same rows in theta_dot_a.
    pub e_map: Mat,
    pub g: Mat,
    pub j_a: Mat,
    pub j_b: Mat,
}

/// Row of a unit's rolling rate theta_dot_i or link yaw rate Omega_i in t_a = [w, v_Cx, v_Cy].
///
/// From (V_i): `v_A = v_C + w k x a_i = r theta_dot u + d Omega e`, so
/// `theta_dot = u . v_A / r` and `Omega = e . v_A / d`.
fn unit_row(g: &mut Graph, u: &WheelUnit, t: Trig, kind: JointKind) -> [Id; 3] {
    let [ax, ay] = u.axis;
    let ns = g.neg(t.s);
    let (dir, scale) = match kind {
        JointKind::Drive => ([t.c, t.s], 1.0 / u.radius),
        JointKind::Steer => ([ns, t.c], 1.0 / u.trail),
    };
    // dir . (k x a) with k x a = (-a_y, a_x)
    let k1 = g.constant(-ay);
    let k2 = g.constant(ax);
    let p1 = g.mul(k1, dir[0]);
    let p2 = g.mul(k2, dir[1]);
    let lever = g.add(p1, p2);
    let sc = g.constant(scale);
    [g.mul(sc, lever), g.mul(sc, dir[0]), g.mul(sc, dir[1])]
}

/// (theta_dot_i, Omega_i) for a platform twist `t` = [w, v_x, v_y], through v_A.
fn unit_rates(g: &mut Graph, u: &WheelUnit, tr: Trig, t: [Id; 3]) -> (Id, Id) {
    let [ax, ay] = u.axis;
    let kx = g.constant(-ay);
    let ky = g.constant(ax);
    let wx = g.mul(kx, t[0]);
    let wy = g.mul(ky, t[0]);
    let vax = g.add(t[1], wx);
    let vay = g.add(t[2], wy);
    let a = g.mul(tr.c, vax);
    let b = g.mul(tr.s, vay);
    let along = g.add(a, b);
    let a = g.mul(tr.s, vax);
    let b = g.mul(tr.c, vay);
    let across = g.sub(b, a);
    let ir = g.constant(1.0 / u.radius);
    let id = g.constant(1.0 / u.trail);
    (g.mul(ir, along), g.mul(id, across))
}

fn det3(g: &mut Graph, m: &[[Id; 3]; 3]) -> (Id, [[Id; 3]; 3]) {
    // Cofactors C_ij; adj = C^T.
    let mut cof = [[g.zero(); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
            let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
            let a = g.mul(m[r0][c0], m[r1][c1]);
            let b = g.mul(m[r0][c1], m[r1][c0]);
            cof[i][j] = g.sub(a, b);
        }
    }
    let terms: Vec<Id> = (0..3).map(|j| g.mul(m[0][j], cof[0][j])).collect();
    let det = g.sum(&terms);
    let mut adj = cof;
    for (i, row) in adj.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = cof[j][i];
        }
    }
    (det, adj)
}

impl Kinematics {
    /// Symbols, Tp, t_a and the per-unit rates; derivatives follow in `with_rates`.
    pub fn new(g: &mut Graph, v: &Vehicle) -> Kinematics {
        let n = v.n();
        let psi: Vec<Id> = (1..=n).map(|i| g.symbol(&format!("psi_{i}"))).collect();
        let rates = [0, 1, 2].map(|k| g.symbol(&format!("rate_{k}")));
        let trig: Vec<Trig> = psi
            .iter()
            .map(|&p| Trig {
                c: g.cos(p),
                s: g.sin(p),
            })
            .collect();
        let independent = v.independent;
        // P_a: rows of the independent joints in t_a (Omega_i - w for a steer joint).
        let mut pa = [[g.zero(); 3]; 3];
        for (k, j) in independent.iter().enumerate() {
            let mut row = unit_row(g, &v.units[j.unit], trig[j.unit], j.kind);
            if j.kind == JointKind::Steer {
                let one = g.one();
                row[0] = g.sub(row[0], one);
            }
            pa[k] = row;
        }
        let (det, adj) = det3(g, &pa);
        let norms: Vec<Id> = pa
            .iter()
            .map(|r| {
                let sq: Vec<Id> = r.iter().map(|&x| g.mul(x, x)).collect();
                g.sum(&sq)
            })
            .collect();
        let scale_sq = g.product(&norms);
        let inv_det = g.recip(det);
        let mut tp = Mat::zeros(g, 3, 3);
        for i in 0..3 {
            for j in 0..3 {
                let e = g.mul(adj[i][j], inv_det);
                let s = g.bind(&format!("tp_{i}{j}"), e);
                tp.set(i, j, s);
            }
        }
        let names = ["w", "v_x", "v_y"];
        let t_a = [0, 1, 2].map(|i| {
            let terms: Vec<Id> = (0..3).map(|k| g.mul(tp.get(i, k), rates[k])).collect();
            let e = g.sum(&terms);
            g.bind(names[i], e)
        });
        let mut roll = Vec::with_capacity(n);
        let mut omega = Vec::with_capacity(n);
        let mut psi_dot = Vec::with_capacity(n);
        for (i, u) in v.units.iter().enumerate() {
            let (r, o) = unit_rates(g, u, trig[i], t_a);
            let roll_i = match independent.iter().position(|j| *j == Joint::drive(i)) {
                Some(k) => rates[k],
                None => g.bind(&format!("theta_dot_{}", i + 1), r),
            };
            let (omega_i, psi_dot_i) = match independent.iter().position(|j| *j == Joint::steer(i))
            {
                Some(k) => (g.add(t_a[0], rates[k]), rates[k]),
                None => {
                    let o = g.bind(&format!("omega_{}", i + 1), o);
                    (o, g.sub(o, t_a[0]))
                }
            };
            roll.push(roll_i);
            omega.push(omega_i);
            psi_dot.push(psi_dot_i);
        }
        // Z and E = Z Tp, rows: t_a, then (theta_dot_i, Omega_i) per unit.
        let mut z_rows = vec![];
        let id3 = Mat::identity(g, 3);
        for i in 0..3 {
            z_rows.push(id3.row(i).entries().to_vec());
        }
        for (i, u) in v.units.iter().enumerate() {
            z_rows.push(unit_row(g, u, trig[i], JointKind::Drive).to_vec());
            z_rows.push(unit_row(g, u, trig[i], JointKind::Steer).to_vec());
        }
        let z_map = Mat::from_rows(&z_rows);
        let mut e_rows: Vec<Vec<Id>> = (0..3).map(|i| tp.row(i).entries().to_vec()).collect();
        for (i, u) in v.units.iter().enumerate() {
            let mut rr = vec![];
            let mut oo = vec![];
            for k in 0..3 {
                let col = [tp.get(0, k), tp.get(1, k), tp.get(2, k)];
                let (mut r, mut o) = unit_rates(g, u, trig[i], col);
                if let Some(kk) = independent.iter().position(|j| *j == Joint::drive(i)) {
                    r = g.constant(if kk == k { 1.0 } else { 0.0 });
                }
                if let Some(kk) = independent.iter().position(|j| *j == Joint::steer(i)) {
                    let e = g.constant(if kk == k { 1.0 } else { 0.0 });
                    o = g.add(col[0], e);
                }
                rr.push(r);
                oo.push(o);
            }
            e_rows.push(rr);
            e_rows.push(oo);
        }
        let e_map = Mat::from_rows(&e_rows);
        // G: rows of the dependent joints (canonical order), then w.
        let mut g_rows = vec![];
        for j in (0..2 * n).map(Joint::from_canonical) {
            if independent.contains(&j) {
                continue;
            }
            let row = match j.kind {
                JointKind::Drive => e_rows[3 + 2 * j.unit].clone(),
                JointKind::Steer => (0..3)
                    .map(|k| g.sub(e_rows[4 + 2 * j.unit][k], tp.get(0, k)))
                    .collect(),
            };
            g_rows.push(row);
        }
        g_rows.push(tp.row(0).entries().to_vec());
        let gm = Mat::from_rows(&g_rows);
        let (j_a, j_b) = constraint_jacobians(g, v, &trig);
        let zero3 = Mat::zeros(g, 3, 3);
        Kinematics {
            psi,
            rates,
            trig,
            independent,
            pivot: Pivot {
                det,
                scale_sq,
                recip: inv_det,
            },
            tp,
            tp_dot: zero3,
            t_a,
            roll,
            omega,
            psi_dot,
            z_map,
            e_map,
            g: gm,
            j_a,
            j_b,
        }
    }

    /// Sets the steering rates and the derivatives of Tp, t_a and the unit rates in `d`;
    /// fills Tp_dot (14).
    ///
    /// `Tp_dot = -Tp P_a_dot Tp` (the derivative of a matrix inverse), with
    /// `P_a_dot` from the chain rule. Along the motion with theta_dot_a fixed,
    /// `t_a_dot = -Tp (P_a_dot t_a)`, and since `u_i' = psi_dot_i e_i`,
    /// `e_i' = -psi_dot_i u_i`, the rotating part of each unit's rates is
    /// `P_theta_i' t_a = psi_dot_i d_i Omega_i / r_i` and
    /// `P_Omega_i' t_a = -psi_dot_i r_i theta_dot_i / d_i`: no trigonometry is
    /// differentiated twice.
    pub fn with_rates(mut self, g: &mut Graph, d: &mut TimeDerivative, v: &Vehicle) -> Kinematics {
        for (i, &p) in self.psi.iter().enumerate() {
            d.rate(g, p, self.psi_dot[i]);
        }
        // P_a rows are rows of Z: drive -> 3 + 2u, steer -> 4 + 2u (minus the w column).
        let pa_rows: Vec<Vec<Id>> = self
            .independent
            .iter()
            .map(|j| {
                let r = 3 + 2 * j.unit + usize::from(j.kind == JointKind::Steer);
                self.z_map.row(r).entries().to_vec()
            })
            .collect();
        let pa = Mat::from_rows(&pa_rows);
        let pa_dot = pa.derivative(g, d);
        // The rotating part of a unit's (theta_dot, Omega) rows applied to t_a.
        let turning: Vec<(Id, Id)> = v
            .units
            .iter()
            .enumerate()
            .map(|(i, u)| {
                let a = g.constant(u.trail / u.radius);
                let b = g.constant(-u.radius / u.trail);
                let roll = g.product(&[a, self.psi_dot[i], self.omega[i]]);
                let yaw = g.product(&[b, self.psi_dot[i], self.roll[i]]);
                (
                    g.bind(&format!("roll_turn_{}", i + 1), roll),
                    g.bind(&format!("yaw_turn_{}", i + 1), yaw),
                )
            })
            .collect();
        let y_rows: Vec<Id> = self
            .independent
            .iter()
            .map(|j| match j.kind {
                JointKind::Drive => turning[j.unit].0,
                JointKind::Steer => turning[j.unit].1,
            })
            .collect();
        let y = Mat::column(&y_rows);
        let tpy = self.tp.mul(g, &y);
        let t_a_dot: Vec<Id> = tpy.entries().iter().map(|&x| g.neg(x)).collect();
        let inner = pa_dot.mul(g, &self.tp);
        let prod = self.tp.mul(g, &inner);
        let mut tp_dot = Mat::zeros(g, 3, 3);
        for i in 0..3 {
            for j in 0..3 {
                let e = g.neg(prod.get(i, j));
                let s = g.bind(&format!("tp_dot_{i}{j}"), e);
                tp_dot.set(i, j, s);
            }
        }
        for i in 0..3 {
            for j in 0..3 {
                d.rate(g, self.tp.get(i, j), tp_dot.get(i, j));
            }
            d.rate(g, self.t_a[i], t_a_dot[i]);
        }
        // theta_dot_i = u . v_A / r and Omega_i = e . v_A / d, differentiated as above.
        for (i, u) in v.units.iter().enumerate() {
            let tr = self.trig[i];
            let kx = g.constant(-u.axis[1]);
            let ky = g.constant(u.axis[0]);
            let wx = g.mul(kx, self.t_a[0]);
            let wy = g.mul(ky, self.t_a[0]);
            let vax = g.add(self.t_a[1], wx);
            let vay = g.add(self.t_a[2], wy);
            let (dx, dy) = (d.of(g, vax), d.of(g, vay));
            let along = {
                let a = g.mul(tr.c, dx);
                let b = g.mul(tr.s, dy);
                g.add(a, b)
            };
            let across = {
                let a = g.mul(tr.c, dy);
                let b = g.mul(tr.s, dx);
                g.sub(a, b)
            };
            let (roll_turn, yaw_turn) = turning[i];
            if g.definition_of(self.roll[i]).is_some() {
                let ir = g.constant(1.0 / u.radius);
                let x = g.mul(ir, along);
                let rate = g.add(roll_turn, x);
                d.rate(g, self.roll[i], rate);
            }
            if g.definition_of(self.omega[i]).is_some() {
                let id = g.constant(1.0 / u.trail);
                let x = g.mul(id, across);
                let rate = g.add(yaw_turn, x);
                d.rate(g, self.omega[i], rate);
            }
        }
        self.tp_dot = tp_dot;
        self
    }
}

/// J_a and J_b (10): rows 2(k-2), 2(k-2)+1 are the x, y parts of (V_1) - (V_k).
fn constraint_jacobians(g: &mut Graph, v: &Vehicle, trig: &[Trig]) -> (Mat, Mat) {
    let n = v.n();
    let m = 2 * n - 2;
    // Coefficients in (V_i) of every variable of q = (joints in canonical order, w).
    let coeffs = |g: &mut Graph, i: usize| -> Vec<(usize, [Id; 2])> {
        let u = &v.units[i];
        let t = trig[i];
        let r = g.constant(u.radius);
        let d = g.constant(u.trail);
        let ns = g.neg(t.s);
        let ru = [g.mul(r, t.c), g.mul(r, t.s)];
        let de = [g.mul(d, ns), g.mul(d, t.c)];
        let kxa = [g.constant(-u.axis[1]), g.constant(u.axis[0])];
        let wv = [g.sub(de[0], kxa[0]), g.sub(de[1], kxa[1])];
        vec![(2 * i, ru), (2 * i + 1, de), (2 * n, wv)]
    };
    let mut full = Mat::zeros(g, m, 2 * n + 1);
    let c1 = coeffs(g, 0);
    for k in 1..n {
        let ck = coeffs(g, k);
        for c in 0..2 {
            let row = 2 * (k - 1) + c;
            for (var, val) in &c1 {
                let x = g.add(full.get(row, *var), val[c]);
                full.set(row, *var, x);
            }
            for (var, val) in &ck {
                let x = g.sub(full.get(row, *var), val[c]);
                full.set(row, *var, x);
            }
        }
    }
    let mut j_a = Mat::zeros(g, m, 3);
    for (k, j) in v.independent.iter().enumerate() {
        for row in 0..m {
            let x = g.neg(full.get(row, j.canonical()));
            j_a.set(row, k, x);
        }
    }
    let dependent: Vec<usize> = (0..2 * n)
        .filter(|&c| !v.independent.iter().any(|j| j.canonical() == c))
        .chain(std::iter::once(2 * n))
        .collect();
    let mut j_b = Mat::zeros(g, m, m);
    for (col, &var) in dependent.iter().enumerate() {
        for row in 0..m {
            j_b.set(row, col, full.get(row, var));
        }
    }
    (j_a, j_b)
}
