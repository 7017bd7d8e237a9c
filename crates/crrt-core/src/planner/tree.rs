//! The search tree: positions, parents, children, costs.

use crate::geom::Vec2;

/// A node of the tree.
#[derive(Debug, Clone)]
pub struct Node {
    /// Position (mm).
    pub p: Vec2,
    /// Parent index (`None` for the root).
    pub parent: Option<usize>,
    /// Path length from the root (mm).
    pub cost: f64,
    /// Children indices.
    pub children: Vec<usize>,
    /// `curvature` test: tangent length taken at the parent's corner by this edge.
    pub tan_at_parent: f64,
}

/// A rooted tree with cost propagation.
#[derive(Debug, Clone, Default)]
pub struct Tree {
    /// All nodes; index 0 is the root.
    pub nodes: Vec<Node>,
}

impl Tree {
    /// A tree holding only the root at `p`.
    pub fn new(p: Vec2) -> Self {
        Tree {
            nodes: vec![Node {
                p,
                parent: None,
                cost: 0.0,
                children: Vec::new(),
                tan_at_parent: 0.0,
            }],
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Always false: a tree holds at least its root.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Adds a child of `parent` at `p`; returns its index.
    pub fn add(&mut self, p: Vec2, parent: usize, tan_at_parent: f64) -> usize {
        let id = self.nodes.len();
        let cost = self.nodes[parent].cost + (p - self.nodes[parent].p).norm();
        self.nodes.push(Node {
            p,
            parent: Some(parent),
            cost,
            children: Vec::new(),
            tan_at_parent,
        });
        self.nodes[parent].children.push(id);
        id
    }

    /// Direction of the edge into `n` (`None` for the root).
    pub fn incoming(&self, n: usize) -> Option<Vec2> {
        self.nodes[n]
            .parent
            .map(|p| self.nodes[n].p - self.nodes[p].p)
    }

    /// Moves `n` under `new_parent` and updates the costs of its subtree.
    pub fn reparent(&mut self, n: usize, new_parent: usize, tan_at_parent: f64) {
        if let Some(old) = self.nodes[n].parent {
            self.nodes[old].children.retain(|&c| c != n);
        }
        self.nodes[n].parent = Some(new_parent);
        self.nodes[n].tan_at_parent = tan_at_parent;
        self.nodes[new_parent].children.push(n);
        let new_cost =
            self.nodes[new_parent].cost + (self.nodes[n].p - self.nodes[new_parent].p).norm();
        let delta = new_cost - self.nodes[n].cost;
        let mut stack = vec![n];
        while let Some(k) = stack.pop() {
            self.nodes[k].cost += delta;
            stack.extend(self.nodes[k].children.iter().copied());
        }
    }

    /// Positions from the root to `n`.
    pub fn path_to(&self, n: usize) -> Vec<Vec2> {
        let mut out = vec![self.nodes[n].p];
        let mut k = n;
        while let Some(p) = self.nodes[k].parent {
            out.push(self.nodes[p].p);
            k = p;
        }
        out.reverse();
        out
    }

    /// All (parent, child) edges.
    pub fn edges(&self) -> Vec<(Vec2, Vec2)> {
        self.nodes
            .iter()
            .filter_map(|n| n.parent.map(|p| (self.nodes[p].p, n.p)))
            .collect()
    }
}
