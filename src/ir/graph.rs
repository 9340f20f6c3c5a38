//! The loss graph: an arena of typed nodes, operands before users.
//!
//! Every node is either a scalar or a 3-vector ([`Shape`]). Leaves are
//! constants or *moving* leaves, functions of the unknown pose: a point or a
//! direction rigidly attached to the gripper (and the object it holds).
//! [`GraphBuilder`] folds every node whose operands are all constant and
//! shares structurally equal nodes (hash-consing, i.e. common-subexpression
//! elimination), so the graph that reaches the solver only contains work
//! that depends on the pose.

use super::num::{self, Num};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// FNV-1a: the interning keys are a few machine words, where SipHash's
/// flood resistance buys nothing and costs a third of the lowering time.
#[derive(Default)]
struct Fnv(u64);

impl Hasher for Fnv {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        let mut h = if self.0 == 0 {
            0xcbf29ce484222325
        } else {
            self.0
        };
        for b in bytes {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x100000001b3);
        }
        self.0 = h;
    }
}

/// Handle of a node in [`Graph::nodes`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);

impl NodeId {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// What a node's value looks like.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Shape {
    Scalar,
    Vec3,
}

/// Scalar-valued operations of one operand.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Op1 {
    Neg,
    Abs,
    /// Euclidean norm of a 3-vector.
    Norm,
    /// Unit vector of a 3-vector.
    Normalize,
    /// Component `0..3` of a 3-vector.
    Component(u8),
}

/// Operations of two operands; shapes are checked by the builder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Op2 {
    Add,
    Sub,
    /// scalar·scalar, scalar·vec3 or vec3·scalar.
    Mul,
    /// lhs / scalar.
    Div,
    Dot,
    Cross,
    /// Unsigned angle between two 3-vectors, radians.
    Angle,
    /// Projection of lhs onto the (unit) direction rhs.
    Project,
    Min,
    Max,
}

/// One node.
#[derive(Clone, Debug, PartialEq)]
pub enum Node {
    Scalar(f64),
    Vec3([f64; 3]),
    /// A point on the gripper: `pivot + t + R·offset`, `offset` being its
    /// position relative to the pivot at the start of the pose block.
    MovingPoint {
        offset: [f64; 3],
        name: String,
    },
    /// A direction on the gripper: `R·dir`.
    MovingDir {
        dir: [f64; 3],
        name: String,
    },
    Unary(Op1, NodeId),
    Binary(Op2, NodeId, NodeId),
}

impl Node {
    /// Hash-consing key: floats by their bits so equal constants share.
    fn key(&self) -> NodeKey {
        match self {
            Node::Scalar(v) => NodeKey::Scalar(v.to_bits()),
            Node::Vec3(v) => NodeKey::Vec3(v.map(f64::to_bits)),
            Node::MovingPoint { offset, .. } => NodeKey::Point(offset.map(f64::to_bits)),
            Node::MovingDir { dir, .. } => NodeKey::Dir(dir.map(f64::to_bits)),
            Node::Unary(op, a) => NodeKey::Unary(*op, *a),
            Node::Binary(op, a, b) => NodeKey::Binary(*op, *a, *b),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum NodeKey {
    Scalar(u64),
    Vec3([u64; 3]),
    Point([u64; 3]),
    Dir([u64; 3]),
    Unary(Op1, NodeId),
    Binary(Op2, NodeId, NodeId),
}

/// A value of either shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value<T> {
    S(T),
    V([T; 3]),
}

impl<T: Num> Value<T> {
    /// The scalar (the first component of a 3-vector, which the builder's
    /// shape checks never ask for).
    pub fn scalar(&self) -> T {
        match self {
            Value::S(s) => *s,
            Value::V(v) => v[0],
        }
    }
    /// The 3-vector (a scalar broadcast, likewise never asked for).
    pub fn vec3(&self) -> [T; 3] {
        match self {
            Value::V(v) => *v,
            Value::S(s) => [*s, *s, *s],
        }
    }
}

/// The node arena.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Graph {
    pub nodes: Vec<Node>,
    pub shapes: Vec<Shape>,
}

/// The pose the moving leaves are evaluated at: rotation `r` (row-major) and
/// the pivot's world position `pivot + t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeafPose {
    pub rotation: [[f64; 3]; 3],
    pub pivot: [f64; 3],
}

impl LeafPose {
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        [
            r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
            r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
            r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
        ]
    }
}

impl Graph {
    /// Drops every node no root depends on (dead-code elimination after
    /// folding), keeping the order, and renumbers `roots` accordingly.
    pub fn retain_reachable(&mut self, roots: &mut [NodeId]) {
        let mut live = vec![false; self.nodes.len()];
        for r in roots.iter() {
            live[r.index()] = true;
        }
        for i in (0..self.nodes.len()).rev() {
            if !live[i] {
                continue;
            }
            match &self.nodes[i] {
                Node::Unary(_, a) => live[a.index()] = true,
                Node::Binary(_, a, b) => {
                    live[a.index()] = true;
                    live[b.index()] = true;
                }
                _ => {}
            }
        }
        let mut new_id = vec![NodeId(0); self.nodes.len()];
        let mut nodes = Vec::with_capacity(self.nodes.len());
        let mut shapes = Vec::with_capacity(self.nodes.len());
        for (i, node) in std::mem::take(&mut self.nodes).into_iter().enumerate() {
            if !live[i] {
                continue;
            }
            new_id[i] = NodeId(nodes.len() as u32);
            nodes.push(match node {
                Node::Unary(op, a) => Node::Unary(op, new_id[a.index()]),
                Node::Binary(op, a, b) => Node::Binary(op, new_id[a.index()], new_id[b.index()]),
                other => other,
            });
            shapes.push(self.shapes[i]);
        }
        for r in roots.iter_mut() {
            *r = new_id[r.index()];
        }
        self.nodes = nodes;
        self.shapes = shapes;
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Evaluates every node at `pose` into `out` (reused between calls).
    pub fn eval<T: Num>(&self, pose: &LeafPose, out: &mut Vec<Value<T>>) {
        out.clear();
        out.resize(self.nodes.len(), Value::S(T::constant(0.0)));
        for (i, node) in self.nodes.iter().enumerate() {
            // Operands come first, so they are all in `done`; writing the
            // result in place avoids copying 6-wide dual vectors around.
            let (done, rest) = out.split_at_mut(i);
            let Some(slot) = rest.first_mut() else { break };
            match node {
                Node::Scalar(v) => *slot = Value::S(T::constant(*v)),
                Node::Vec3(v) => *slot = Value::V(v.map(T::constant)),
                Node::MovingPoint { offset, .. } => {
                    let q = pose.rotate(*offset);
                    let p = [0, 1, 2].map(|k| pose.pivot[k] + q[k]);
                    *slot = Value::V(T::point_leaf(p, q));
                }
                Node::MovingDir { dir, .. } => *slot = Value::V(T::dir_leaf(pose.rotate(*dir))),
                Node::Unary(op, a) => *slot = apply1(*op, &done[a.index()]),
                Node::Binary(op, a, b) => *slot = apply2(*op, &done[a.index()], &done[b.index()]),
            }
        }
    }
}

fn vmap<T: Num>(a: [T; 3], f: impl Fn(T) -> T) -> [T; 3] {
    [f(a[0]), f(a[1]), f(a[2])]
}

fn vzip<T: Num>(a: [T; 3], b: [T; 3], f: impl Fn(T, T) -> T) -> [T; 3] {
    [f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2])]
}

/// Applies a unary operation.
pub fn apply1<T: Num>(op: Op1, a: &Value<T>) -> Value<T> {
    match (op, a) {
        (Op1::Neg, Value::S(s)) => Value::S(-*s),
        (Op1::Neg, Value::V(v)) => Value::V(vmap(*v, |x| -x)),
        (Op1::Abs, Value::S(s)) => Value::S(s.abs()),
        (Op1::Abs, Value::V(v)) => Value::V(vmap(*v, Num::abs)),
        (Op1::Norm, v) => Value::S(num::norm(v.vec3())),
        (Op1::Normalize, v) => {
            let v = v.vec3();
            let n = num::norm(v);
            if n.value() == 0.0 {
                Value::V(v)
            } else {
                Value::V(vmap(v, |x| x / n))
            }
        }
        (Op1::Component(k), v) => Value::S(v.vec3()[usize::from(k.min(2))]),
    }
}

/// Applies a binary operation.
pub fn apply2<T: Num>(op: Op2, a: &Value<T>, b: &Value<T>) -> Value<T> {
    use Value::{S, V};
    match (op, a, b) {
        (Op2::Add, S(x), S(y)) => S(*x + *y),
        (Op2::Add, x, y) => V(vzip(x.vec3(), y.vec3(), |p, q| p + q)),
        (Op2::Sub, S(x), S(y)) => S(*x - *y),
        (Op2::Sub, x, y) => V(vzip(x.vec3(), y.vec3(), |p, q| p - q)),
        (Op2::Mul, S(x), S(y)) => S(*x * *y),
        (Op2::Mul, S(x), V(v)) | (Op2::Mul, V(v), S(x)) => V(vmap(*v, |p| p * *x)),
        (Op2::Mul, x, y) => V(vzip(x.vec3(), y.vec3(), |p, q| p * q)),
        (Op2::Div, S(x), y) => S(*x / y.scalar()),
        (Op2::Div, V(v), y) => {
            let s = y.scalar();
            V(vmap(*v, |p| p / s))
        }
        (Op2::Dot, x, y) => S(num::dot(x.vec3(), y.vec3())),
        (Op2::Cross, x, y) => V(num::cross(x.vec3(), y.vec3())),
        (Op2::Angle, x, y) => S(num::angle(x.vec3(), y.vec3())),
        (Op2::Project, x, y) => {
            let d = y.vec3();
            let s = num::dot(x.vec3(), d) / num::dot(d, d);
            V(vmap(d, |p| p * s))
        }
        (Op2::Min, x, y) => S(x.scalar().min(y.scalar())),
        (Op2::Max, x, y) => S(x.scalar().max(y.scalar())),
    }
}

/// Builds a [`Graph`] with constant folding and common-subexpression
/// elimination.
#[derive(Debug, Default)]
pub struct GraphBuilder {
    graph: Graph,
    interned: HashMap<NodeKey, NodeId, BuildHasherDefault<Fnv>>,
}

impl GraphBuilder {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn finish(self) -> Graph {
        self.graph
    }

    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    pub fn shape(&self, id: NodeId) -> Shape {
        self.graph.shapes[id.index()]
    }

    /// The constant value of a node, if it is one.
    pub fn constant(&self, id: NodeId) -> Option<Value<f64>> {
        match &self.graph.nodes[id.index()] {
            Node::Scalar(v) => Some(Value::S(*v)),
            Node::Vec3(v) => Some(Value::V(*v)),
            _ => None,
        }
    }

    fn intern(&mut self, node: Node, shape: Shape) -> NodeId {
        let key = node.key();
        if let Some(id) = self.interned.get(&key) {
            return *id;
        }
        let id = NodeId(self.graph.nodes.len() as u32);
        self.graph.nodes.push(node);
        self.graph.shapes.push(shape);
        self.interned.insert(key, id);
        id
    }

    fn constant_node(&mut self, value: Value<f64>) -> NodeId {
        match value {
            // -0.0 and 0.0 fold to one constant.
            Value::S(v) => self.scalar(v),
            Value::V(v) => self.vec3(v),
        }
    }

    pub fn scalar(&mut self, v: f64) -> NodeId {
        self.intern(Node::Scalar(v + 0.0), Shape::Scalar)
    }

    pub fn vec3(&mut self, v: [f64; 3]) -> NodeId {
        self.intern(Node::Vec3(v.map(|x| x + 0.0)), Shape::Vec3)
    }

    pub fn moving_point(&mut self, offset: [f64; 3], name: String) -> NodeId {
        self.intern(Node::MovingPoint { offset, name }, Shape::Vec3)
    }

    pub fn moving_dir(&mut self, dir: [f64; 3], name: String) -> NodeId {
        self.intern(Node::MovingDir { dir, name }, Shape::Vec3)
    }

    pub fn unary(&mut self, op: Op1, a: NodeId) -> NodeId {
        if let Some(v) = self.constant(a) {
            return self.constant_node(apply1(op, &v));
        }
        let shape = match (op, self.shape(a)) {
            (Op1::Neg | Op1::Abs, s) => s,
            (Op1::Normalize, _) => Shape::Vec3,
            (Op1::Norm | Op1::Component(_), _) => Shape::Scalar,
        };
        self.intern(Node::Unary(op, a), shape)
    }

    pub fn binary(&mut self, op: Op2, a: NodeId, b: NodeId) -> NodeId {
        if let (Some(x), Some(y)) = (self.constant(a), self.constant(b)) {
            return self.constant_node(apply2(op, &x, &y));
        }
        // x + 0, 0 + x and x − 0 are x (when the shapes agree).
        let is_zero = |id: NodeId| match self.constant(id) {
            Some(Value::S(v)) => v == 0.0,
            Some(Value::V(v)) => v == [0.0; 3],
            None => false,
        };
        let same_shape = self.shape(a) == self.shape(b);
        if same_shape && matches!(op, Op2::Add | Op2::Sub) && is_zero(b) {
            return a;
        }
        if same_shape && op == Op2::Add && is_zero(a) {
            return b;
        }
        // Commutative operations get a canonical operand order so `a+b` and
        // `b+a` share one node.
        let (a, b) = match op {
            Op2::Add | Op2::Mul | Op2::Dot | Op2::Min | Op2::Max | Op2::Angle if b < a => (b, a),
            _ => (a, b),
        };
        let (sa, sb) = (self.shape(a), self.shape(b));
        let shape = match op {
            Op2::Dot | Op2::Angle | Op2::Min | Op2::Max => Shape::Scalar,
            Op2::Cross | Op2::Project => Shape::Vec3,
            Op2::Add | Op2::Sub | Op2::Mul if sa == Shape::Scalar && sb == Shape::Scalar => {
                Shape::Scalar
            }
            Op2::Add | Op2::Sub | Op2::Mul => Shape::Vec3,
            Op2::Div => sa,
        };
        self.intern(Node::Binary(op, a, b), shape)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_fold_and_equal_nodes_are_shared() {
        let mut b = GraphBuilder::new();
        let two = b.scalar(2.0);
        let three = b.scalar(3.0);
        let six = b.binary(Op2::Mul, two, three);
        assert_eq!(b.constant(six), Some(Value::S(6.0)));
        let p = b.moving_point([0.1, 0.0, 0.0], "p".into());
        let d = b.moving_dir([0.0, 0.0, 1.0], "d".into());
        let ab = b.binary(Op2::Dot, p, d);
        let ba = b.binary(Op2::Dot, d, p);
        assert_eq!(ab, ba);
        let again = b.moving_point([0.1, 0.0, 0.0], "p".into());
        assert_eq!(again, p);
        let minus_zero = b.scalar(-0.0);
        let zero = b.scalar(0.0);
        assert_eq!(minus_zero, zero);
        // Sub is not commutative: two nodes.
        let s1 = b.binary(Op2::Sub, p, d);
        let s2 = b.binary(Op2::Sub, d, p);
        assert_ne!(s1, s2);
        let g = b.finish();
        // 2, 3, 6, p, d, dot, 0, p−d, d−p
        assert_eq!(g.len(), 9);
        assert_eq!(g.shapes[ab.index()], Shape::Scalar);
    }
}
