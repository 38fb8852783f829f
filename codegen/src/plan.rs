//! Common-subexpression elimination: which nodes of a function become `let`s.
//!
//! Every node reachable from a function's outputs that is used more than once
//! (or is a bound symbol, or a guarded pivot) becomes one `let` temporary;
//! the rest are inlined where they are used. Lets are emitted in node-id
//! order, which is topological and deterministic (a product whose negation is
//! also used comes at the older of the two ids: its factors are older still).

use std::collections::{BTreeSet, HashMap};
use std::fmt;

use wmr_derive::expr::{Graph, Id, Node};
use wmr_derive::mechanics::Pivot;

/// A division the generated code may perform only after checking its pivot.
#[derive(Debug, Clone, Copy)]
pub struct Guard {
    /// The `Recip` node.
    pub recip: Id,
    /// The pivot it inverts.
    pub pivot: Id,
    /// The squared scale the pivot is measured against.
    pub scale_sq: Id,
}

impl Guard {
    /// The check of the derivation's one division: det P_a against its scale (section 4).
    pub fn of(pivot: &Pivot) -> Self {
        Guard {
            recip: pivot.recip,
            pivot: pivot.det,
            scale_sq: pivot.scale_sq,
        }
    }
}

/// The let-plan of one function.
#[derive(Clone)]
pub struct Plan {
    /// Use counts by node index (0 for unreachable nodes).
    pub uses: Vec<u32>,
    /// Nodes emitted as `let`s, in id order.
    pub lets: BTreeSet<Id>,
    /// Guards whose division is reachable.
    pub guards: Vec<Guard>,
    /// `-k x` products emitted as the negation of a reachable `k x`.
    pub twins: HashMap<Id, Id>,
    /// `k x y ...` products whose non-constant part `x y ...` is shared with other products.
    pub scaled: HashMap<Id, Id>,
    /// The function's outputs.
    pub roots: BTreeSet<Id>,
}

/// A division reachable from a function's outputs that has no run-time check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unguarded {
    /// The `Recip` node.
    pub recip: Id,
}

impl fmt::Display for Unguarded {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "division by node {} without a run-time check",
            self.recip.index()
        )
    }
}

impl std::error::Error for Unguarded {}

impl Plan {
    /// Plans a function with these outputs.
    pub fn new(g: &Graph, roots: &[Id], guards: &[Guard]) -> Result<Plan, Unguarded> {
        let (mut uses, mut active) = count_uses(g, roots, guards)?;
        let twins = find_twins(g, &mut uses);
        let scaled = find_scaled(g, &mut uses, &twins);
        let lets = choose_lets(g, &uses, &twins, &active);
        active.sort_by_key(|gd| gd.recip);
        active.dedup_by_key(|gd| gd.recip);
        Ok(Plan {
            uses,
            lets,
            guards: active,
            twins,
            scaled,
            roots: roots.iter().copied().collect(),
        })
    }

    /// The lets in the order they are emitted: by id, except that a product whose negation
    /// `-k x` is also used comes at the negation's place where that is older (its other
    /// factors are older still), so that every use reads the let.
    pub fn let_order(&self) -> Vec<Id> {
        let mut at: HashMap<Id, Id> = HashMap::new();
        for (&neg, &pos) in &self.twins {
            let first = at.entry(pos).or_insert(pos);
            *first = (*first).min(neg);
        }
        let mut lets: Vec<Id> = self.lets.iter().copied().collect();
        lets.sort_by_key(|id| (at.get(id).copied().unwrap_or(*id), *id));
        lets
    }

    /// The lets with every product `k x y` over a shared `x y` that only sums use, each
    /// beside another term of magnitude k, inlined instead (one multiplication a use, which
    /// such a sum shares with its other terms of magnitude k), or `None` where there is no
    /// such product.
    pub fn lets_inlining_scaled(&self, g: &Graph) -> Option<BTreeSet<Id>> {
        // Per scaled let: how often it is a term of a sum (a negative product counting for
        // its twin), and how often beside another term of its magnitude.
        let mut seen: HashMap<Id, (u32, u32)> = self
            .scaled
            .keys()
            .filter(|id| self.lets.contains(id))
            .map(|&id| (id, (0, 0)))
            .collect();
        if seen.is_empty() {
            return None;
        }
        let magnitude = |t: Id| match g.node(t) {
            Node::Product(fs) => g.as_const(fs[0]).map(f64::abs),
            _ => None,
        };
        for (i, &u) in self.uses.iter().enumerate() {
            let (true, Node::Sum(ts)) = (u > 0, g.node(node_id(g, i))) else {
                continue;
            };
            for (k, t) in ts.iter().enumerate() {
                let Some(entry) = seen.get_mut(self.twins.get(t).unwrap_or(t)) else {
                    continue;
                };
                entry.0 += 1;
                let paired = magnitude(*t).is_some_and(|m| {
                    ts.iter()
                        .enumerate()
                        .any(|(j, other)| j != k && magnitude(*other) == Some(m))
                });
                entry.1 += u32::from(paired);
            }
        }
        let inlined: Vec<Id> = seen
            .into_iter()
            .filter(|&(id, (n, paired))| paired == n && n == self.uses[id.index()])
            .map(|(id, _)| id)
            .collect();
        if inlined.is_empty() {
            return None;
        }
        let mut lets = self.lets.clone();
        for id in inlined {
            lets.remove(&id);
        }
        Some(lets)
    }
}

/// Pass 1: use counts of every node reachable from the roots, and the guards met on the way.
///
/// A bound symbol uses its definition; a guarded division uses its pivot and scale.
fn count_uses(
    g: &Graph,
    roots: &[Id],
    guards: &[Guard],
) -> Result<(Vec<u32>, Vec<Guard>), Unguarded> {
    let mut uses = vec![0u32; g.len()];
    let mut seen = vec![false; g.len()];
    let mut stack: Vec<Id> = Vec::new();
    for &r in roots {
        uses[r.index()] += 1;
        stack.push(r);
    }
    let mut active: Vec<Guard> = Vec::new();
    while let Some(x) = stack.pop() {
        if seen[x.index()] {
            continue;
        }
        seen[x.index()] = true;
        let mut kids: Vec<Id> = g.children(x).to_vec();
        if let Node::Symbol(s) = g.node(x) {
            kids.extend(g.definition(*s));
        }
        if let Node::Recip(_) = g.node(x) {
            let gd = guards
                .iter()
                .find(|gd| gd.recip == x)
                .ok_or(Unguarded { recip: x })?;
            active.push(*gd);
            // The check reads the pivot and the scale.
            kids.push(gd.pivot);
            kids.push(gd.scale_sq);
        }
        for k in kids {
            uses[k.index()] += 1;
            stack.push(k);
        }
    }
    Ok((uses, active))
}

/// Pass 2: a product -k x beside a reachable k x is that product negated: one value, one let.
fn find_twins(g: &Graph, uses: &mut [u32]) -> HashMap<Id, Id> {
    let mut twins = HashMap::new();
    for i in 0..uses.len() {
        if uses[i] == 0 {
            continue;
        }
        let id = node_id(g, i);
        let Node::Product(fs) = g.node(id) else {
            continue;
        };
        let Some(c) = g.as_const(fs[0]) else { continue };
        if c >= 0.0 || c == -1.0 {
            continue;
        }
        let mut pos = fs.to_vec();
        let Some(k) = g.find(&Node::Const((-c).to_bits())) else {
            continue;
        };
        pos[0] = k;
        if let Some(twin) = g.find(&Node::Product(pos.into())) {
            if uses[twin.index()] > 0 {
                uses[twin.index()] += uses[i];
                twins.insert(id, twin);
            }
        }
    }
    twins
}

/// Pass 3: k x y and k' x y share x y: the shared part counts as a node of its own.
fn find_scaled(g: &Graph, uses: &mut [u32], twins: &HashMap<Id, Id>) -> HashMap<Id, Id> {
    let mut scaled = HashMap::new();
    let mut base_uses: HashMap<Id, u32> = HashMap::new();
    for (i, &u) in uses.iter().enumerate() {
        if u == 0 {
            continue;
        }
        let id = node_id(g, i);
        if twins.contains_key(&id) {
            continue;
        }
        let Node::Product(fs) = g.node(id) else {
            continue;
        };
        if fs.len() < 3 || g.as_const(fs[0]).is_none() {
            continue;
        }
        if let Some(base) = g.find(&Node::Product(fs[1..].into())) {
            scaled.insert(id, base);
            *base_uses.entry(base).or_insert(0) += 1;
        }
    }
    scaled.retain(|_, base| base_uses[base] + uses[base.index()] >= 2);
    for base in scaled.values() {
        uses[base.index()] += 1;
    }
    scaled
}

/// Pass 4: the lets: compound nodes used twice or more, bound symbols, and what guards read.
fn choose_lets(g: &Graph, uses: &[u32], twins: &HashMap<Id, Id>, active: &[Guard]) -> BTreeSet<Id> {
    let compound = |id: Id| matches!(g.node(id), Node::Sum(_) | Node::Product(_) | Node::Recip(_));
    let mut lets = BTreeSet::new();
    for (i, &u) in uses.iter().enumerate() {
        if u == 0 {
            continue;
        }
        let id = node_id(g, i);
        let bound = matches!(g.node(id), Node::Symbol(s) if g.definition(*s).is_some());
        if ((compound(id) && u >= 2) || bound) && !twins.contains_key(&id) {
            lets.insert(id);
        }
    }
    for gd in active {
        lets.insert(gd.recip);
        for x in [gd.pivot, gd.scale_sq] {
            if compound(x) {
                lets.insert(x);
            }
        }
    }
    lets
}

/// The id of the node at an index (ids are dense).
fn node_id(g: &Graph, index: usize) -> Id {
    g.id_at(index)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A graph with two input symbols.
    fn graph() -> (Graph, Id, Id) {
        let mut g = Graph::new();
        let x = g.symbol("x");
        let y = g.symbol("y");
        (g, x, y)
    }

    #[test]
    fn a_product_used_twice_is_a_let_and_one_used_once_is_inlined() {
        let (mut g, x, y) = graph();
        let xy = g.mul(x, y);
        let a = g.add(xy, x);
        let b = g.add(xy, y);
        let both = Plan::new(&g, &[a, b], &[]).unwrap();
        assert_eq!(both.uses[xy.index()], 2);
        assert_eq!(both.lets.iter().copied().collect::<Vec<_>>(), [xy]);
        let one = Plan::new(&g, &[a], &[]).unwrap();
        assert_eq!(one.uses[xy.index()], 1);
        assert!(one.lets.is_empty());
        assert_eq!(one.uses[b.index()], 0, "an unreachable node is not counted");
    }

    #[test]
    fn a_bound_symbol_is_a_let_and_uses_its_definition() {
        let (mut g, x, y) = graph();
        let xy = g.mul(x, y);
        let k = g.bind("k", xy);
        let root = g.add(k, x);
        let plan = Plan::new(&g, &[root], &[]).unwrap();
        assert!(plan.lets.contains(&k));
        assert_eq!(plan.uses[xy.index()], 1);
        assert!(!plan.lets.contains(&xy));
    }

    /// y / (x - y), with its pivot x - y checked against x^2 + y^2.
    fn guarded() -> (Graph, Id, Guard) {
        let (mut g, x, y) = graph();
        let pivot = g.sub(x, y);
        let (xx, yy) = (g.mul(x, x), g.mul(y, y));
        let scale_sq = g.add(xx, yy);
        let recip = g.recip(pivot);
        let quotient = g.mul(y, recip);
        let guard = Guard {
            recip,
            pivot,
            scale_sq,
        };
        (g, quotient, guard)
    }

    #[test]
    fn a_guard_is_planned_only_where_its_division_is_reachable() {
        let (g, quotient, guard) = guarded();
        let plan = Plan::new(&g, &[quotient], &[guard, guard]).unwrap();
        assert_eq!(
            plan.guards.len(),
            1,
            "one guard, however often it is passed"
        );
        for id in [guard.recip, guard.pivot, guard.scale_sq] {
            assert!(plan.lets.contains(&id), "what the check reads is a let");
        }
        let elsewhere = Plan::new(&g, &[guard.scale_sq], &[guard]).unwrap();
        assert!(elsewhere.guards.is_empty());
        assert!(!elsewhere.lets.contains(&guard.recip));
    }

    #[test]
    fn an_unguarded_division_is_an_error() {
        let (g, quotient, guard) = guarded();
        let e = Plan::new(&g, &[quotient], &[]).err().unwrap();
        assert_eq!(e, Unguarded { recip: guard.recip });
        assert!(e.to_string().contains("without a run-time check"));
    }

    #[test]
    fn a_negated_product_is_the_twin_of_its_positive_one() {
        let (mut g, x, y) = graph();
        let (two, minus_two) = (g.constant(2.0), g.constant(-2.0));
        let plus = g.product(&[two, x, y]);
        let minus = g.product(&[minus_two, x, y]);
        let plan = Plan::new(&g, &[plus, minus], &[]).unwrap();
        assert_eq!(plan.twins.get(&minus), Some(&plus));
        assert_eq!(plan.uses[plus.index()], 2);
        assert!(plan.lets.contains(&plus) && !plan.lets.contains(&minus));
        let alone = Plan::new(&g, &[minus], &[]).unwrap();
        assert!(alone.twins.is_empty(), "a twin must be reachable");
    }

    #[test]
    fn products_sharing_their_non_constant_part_share_a_let() {
        let (mut g, x, y) = graph();
        let xy = g.mul(x, y);
        let (three, five) = (g.constant(3.0), g.constant(5.0));
        let a = g.product(&[three, x, y]);
        let b = g.product(&[five, x, y]);
        let plan = Plan::new(&g, &[a, b], &[]).unwrap();
        assert_eq!(plan.scaled.get(&a), Some(&xy));
        assert_eq!(plan.scaled.get(&b), Some(&xy));
        assert!(plan.lets.contains(&xy));
        let one = Plan::new(&g, &[a], &[]).unwrap();
        assert!(one.scaled.is_empty() && one.lets.is_empty());
    }

    #[test]
    fn a_scaled_product_only_sums_use_may_be_inlined_instead() {
        let (mut g, x, y) = graph();
        let xy = g.mul(x, y);
        let (three, five) = (g.constant(3.0), g.constant(5.0));
        let a = g.product(&[three, x, y]);
        let b = g.product(&[five, x, y]);
        // Each sum holds a beside another term of magnitude 3.
        let (x3, y3) = (g.mul(three, x), g.mul(three, y));
        let (s1, s2) = (g.add(a, x3), g.add(a, y3));
        let plan = Plan::new(&g, &[s1, s2, b], &[]).unwrap();
        assert!(plan.lets.contains(&a) && plan.lets.contains(&xy));
        let inlined = plan
            .lets_inlining_scaled(&g)
            .expect("a is only a term of sums");
        assert!(!inlined.contains(&a) && inlined.contains(&xy));
        // Used outside a sum too (a bound symbol's definition), it stays a let.
        let p = g.bind("k", a);
        let plan = Plan::new(&g, &[s1, s2, b, p], &[]).unwrap();
        assert!(plan.lets_inlining_scaled(&g).is_none());
    }
}
