//! Symbolic differentiation on the graph: `d e / d v` by the chain rule,
//! memoised per `(e, v)`, built with the simplifying constructors so that
//! the derivative graph shares its subexpressions with the function's.

use super::{Fun, Graph, Id, Node, Var};

impl Graph {
    /// `d e / d v`, memoised. Derived constants are differentiated through
    /// their definitions when `v` is a parameter and are constant otherwise.
    pub fn diff(&mut self, e: Id, v: Var) -> Id {
        if let Some(&d) = self.diff_memo.get(&(e, v)) {
            return d;
        }
        let d = match self.node(e) {
            Node::Const(_) => self.cst(0.0),
            Node::Var(w) => {
                if w == v {
                    self.cst(1.0)
                } else if let (Var::Derived(j), Var::Param(_)) = (w, v) {
                    let def = self.derived[j];
                    self.diff(def, v)
                } else {
                    self.cst(0.0)
                }
            }
            Node::Add(a, b) => {
                let (da, db) = (self.diff(a, v), self.diff(b, v));
                self.add(da, db)
            }
            Node::Mul(a, b) => {
                let (da, db) = (self.diff(a, v), self.diff(b, v));
                let l = self.mul(da, b);
                let r = self.mul(a, db);
                self.add(l, r)
            }
            Node::Neg(a) => {
                let da = self.diff(a, v);
                self.neg(da)
            }
            Node::Recip(a) => {
                // d(1/a) = -a' / a^2
                let da = self.diff(a, v);
                let a2 = self.powi(a, 2);
                let q = self.div(da, a2);
                self.neg(q)
            }
            Node::PowI(a, n) => {
                let da = self.diff(a, v);
                let p = self.powi(a, n - 1);
                let k = self.cst(n as f64);
                let kp = self.mul(k, p);
                self.mul(kp, da)
            }
            Node::PowF(a, bits) => {
                let c = f64::from_bits(bits);
                let da = self.diff(a, v);
                let p = self.powf(a, c - 1.0);
                let k = self.cst(c);
                let kp = self.mul(k, p);
                self.mul(kp, da)
            }
            Node::Pow(a, b) => {
                // d(a^b) = a^b (b' ln a + b a' / a)
                let (da, db) = (self.diff(a, v), self.diff(b, v));
                let ln_a = self.fun(Fun::Ln, a);
                let t1 = self.mul(db, ln_a);
                let bda = self.mul(b, da);
                let t2 = self.div(bda, a);
                let s = self.add(t1, t2);
                self.mul(e, s)
            }
            Node::Fun(f, a) => {
                let da = self.diff(a, v);
                if self.is(da, 0.0) {
                    return self.memo(e, v, da);
                }
                let outer = match f {
                    Fun::Sqrt => {
                        let two_s = {
                            let two = self.cst(2.0);
                            self.mul(two, e)
                        };
                        self.recip(two_s)
                    }
                    Fun::Exp => e,
                    Fun::Ln => self.recip(a),
                    Fun::Sin => self.fun(Fun::Cos, a),
                    Fun::Cos => {
                        let s = self.fun(Fun::Sin, a);
                        self.neg(s)
                    }
                    Fun::Tan => {
                        let one = self.cst(1.0);
                        let t2 = self.powi(e, 2);
                        self.add(one, t2)
                    }
                    Fun::Atan => {
                        let one = self.cst(1.0);
                        let a2 = self.powi(a, 2);
                        let s = self.add(one, a2);
                        self.recip(s)
                    }
                    Fun::Sinh => self.fun(Fun::Cosh, a),
                    Fun::Cosh => self.fun(Fun::Sinh, a),
                    Fun::Tanh => {
                        let one = self.cst(1.0);
                        let t2 = self.powi(e, 2);
                        self.sub(one, t2)
                    }
                    Fun::Abs => self.fun(Fun::Sign, a),
                    Fun::Sign => self.cst(0.0),
                };
                self.mul(outer, da)
            }
            Node::Profile(k, order, a) => {
                // along its argument, the next derivative of the profile (its
                // harmonics depend on parameters, but a profile is refused
                // wherever the parameter derivative is taken: see `lower`)
                let da = self.diff(a, v);
                if self.is(da, 0.0) {
                    return self.memo(e, v, da);
                }
                let next = self.profile(k, order + 1, a);
                self.mul(next, da)
            }
        };
        self.memo(e, v, d)
    }

    fn memo(&mut self, e: Id, v: Var, d: Id) -> Id {
        self.diff_memo.insert((e, v), d);
        d
    }
}
