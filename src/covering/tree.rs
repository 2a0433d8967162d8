//! The geometry of a covering: a binary tree of splits of one rectangle, stored as its nodes in
//! pre-order, two bits each.
//!
//! A split halves a side `[a, b]` at `m = a + (b - a) / 2` evaluated in binary64; the children
//! are `[a, m]` and `[m, b]`, which together are exactly `[a, b]` whatever `m` is, provided
//! `a < m < b` (checked on reading: a split that does not divide is malformed). So the leaves of
//! a well-formed tree cover the root rectangle exactly, with no gap, by induction on the tree:
//! no interval arithmetic, no sweep, and a reader recomputes every box from the tree alone.

/// One node of the tree.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Node {
    /// A box on which `G` is proven nonsingular.
    Leaf = 0,
    /// A box that lies entirely outside the region to cover (phase chart: above the line
    /// `theta = omega h`); checked, not proven.
    Outside = 1,
    /// Split in frequency; its two children follow (lower half first).
    SplitOmega = 2,
    /// Split in the second coordinate (phase or delay); its two children follow.
    SplitSecond = 3,
}

impl Node {
    fn from_bits(b: u8) -> Node {
        match b & 3 {
            0 => Node::Leaf,
            1 => Node::Outside,
            2 => Node::SplitOmega,
            _ => Node::SplitSecond,
        }
    }
}

/// A closed rectangle `[omega.0, omega.1] x [second.0, second.1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Frequency interval (rad/s).
    pub omega: (f64, f64),
    /// Phase (rad) or delay (s) interval.
    pub second: (f64, f64),
}

/// The binary64 midpoint `a + (b - a) / 2` when it lies strictly inside `(a, b)`.
pub fn midpoint(a: f64, b: f64) -> Option<f64> {
    let m = a + (b - a) * 0.5;
    (a < m && m < b).then_some(m)
}

impl Rect {
    /// The two halves along `node`'s axis (`SplitOmega` or `SplitSecond`), or `None` when the
    /// side cannot be divided in binary64 (or `node` is not a split).
    pub fn split(&self, node: Node) -> Option<(Rect, Rect)> {
        match node {
            Node::SplitOmega => {
                let (a, b) = self.omega;
                let m = midpoint(a, b)?;
                Some((
                    Rect {
                        omega: (a, m),
                        ..*self
                    },
                    Rect {
                        omega: (m, b),
                        ..*self
                    },
                ))
            }
            Node::SplitSecond => {
                let (a, b) = self.second;
                let m = midpoint(a, b)?;
                Some((
                    Rect {
                        second: (a, m),
                        ..*self
                    },
                    Rect {
                        second: (m, b),
                        ..*self
                    },
                ))
            }
            Node::Leaf | Node::Outside => None,
        }
    }
}

/// Packs the nodes four to a byte (first node in the low bits).
pub fn pack(nodes: &[Node]) -> Vec<u8> {
    nodes
        .chunks(4)
        .map(|c| {
            c.iter()
                .enumerate()
                .fold(0u8, |acc, (k, &n)| acc | ((n as u8) << (2 * k)))
        })
        .collect()
}

/// The `count` nodes packed by [`pack`]; the byte length must match and unused bits be zero.
pub fn unpack(bytes: &[u8], count: usize) -> Result<Vec<Node>, String> {
    if bytes.len() != count.div_ceil(4) {
        return Err(format!(
            "{} bytes cannot hold exactly {count} nodes ({} bytes expected, 4 nodes a byte)",
            bytes.len(),
            count.div_ceil(4)
        ));
    }
    let nodes: Vec<Node> = (0..count)
        .map(|k| Node::from_bits(bytes[k / 4] >> (2 * (k % 4))))
        .collect();
    if count % 4 != 0 {
        let last = bytes[bytes.len() - 1] >> (2 * (count % 4));
        if last != 0 {
            return Err("the bits after the last node are not zero".into());
        }
    }
    Ok(nodes)
}

/// A leaf of the tree: its box, what it claims, and its position in pre-order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeafBox {
    /// The box.
    pub rect: Rect,
    /// `Leaf` or `Outside`.
    pub kind: Node,
    /// Index of the node in the pre-order list.
    pub node: usize,
}

/// The leaves of the pre-order tree `nodes` rooted at `root`, in pre-order. Errors name the
/// node: a split that does not divide its side, a tree that ends early, or nodes left over.
pub fn leaves(nodes: &[Node], root: Rect) -> Result<Vec<LeafBox>, String> {
    let mut out = Vec::new();
    let mut stack = vec![root];
    let mut k = 0usize;
    while let Some(rect) = stack.pop() {
        let Some(&node) = nodes.get(k) else {
            return Err(format!(
                "the tree ends after {} nodes with {} boxes still to describe (a box was removed)",
                nodes.len(),
                stack.len() + 1
            ));
        };
        match node {
            Node::Leaf | Node::Outside => out.push(LeafBox {
                rect,
                kind: node,
                node: k,
            }),
            split => {
                let Some((lo, hi)) = rect.split(split) else {
                    return Err(format!(
                        "node {k} splits the box {} along a side that cannot be halved in binary64",
                        describe(&rect)
                    ));
                };
                stack.push(hi);
                stack.push(lo);
            }
        }
        k += 1;
    }
    if k != nodes.len() {
        return Err(format!(
            "the tree is complete after {k} nodes but {} more follow",
            nodes.len() - k
        ));
    }
    Ok(out)
}

/// `[a, b] x [c, d]` for messages, with enough digits to find the box.
pub fn describe(r: &Rect) -> String {
    format!(
        "[{:.9e}, {:.9e}] x [{:.9e}, {:.9e}]",
        r.omega.0, r.omega.1, r.second.0, r.second.1
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> Rect {
        Rect {
            omega: (0.0, 4.0),
            second: (0.0, 1.0),
        }
    }

    #[test]
    fn leaves_tile_the_root_exactly() {
        use Node::*;
        // Split omega; the lower half split in the second axis; everything else a leaf.
        let nodes = [SplitOmega, SplitSecond, Leaf, Outside, Leaf];
        let l = leaves(&nodes, root()).unwrap();
        let rects: Vec<Rect> = l.iter().map(|x| x.rect).collect();
        assert_eq!(
            rects,
            [
                Rect {
                    omega: (0.0, 2.0),
                    second: (0.0, 0.5)
                },
                Rect {
                    omega: (0.0, 2.0),
                    second: (0.5, 1.0)
                },
                Rect {
                    omega: (2.0, 4.0),
                    second: (0.0, 1.0)
                },
            ]
        );
        assert_eq!(l[1].kind, Outside);
        assert_eq!(l.iter().map(|x| x.node).collect::<Vec<_>>(), [2, 3, 4]);
        let packed = pack(&nodes);
        assert_eq!(packed.len(), 2);
        assert_eq!(unpack(&packed, 5).unwrap(), nodes);
    }

    #[test]
    fn malformed_trees_are_refused_with_the_reason() {
        use Node::*;
        let short = leaves(&[SplitOmega, Leaf], root()).unwrap_err();
        assert!(short.contains("a box was removed"), "{short}");
        let long = leaves(&[Leaf, Leaf], root()).unwrap_err();
        assert!(long.contains("1 more follow"), "{long}");
        let tiny = Rect {
            omega: (1.0, 1.0f64.next_up()),
            second: (0.0, 1.0),
        };
        let e = leaves(&[SplitOmega, Leaf, Leaf], tiny).unwrap_err();
        assert!(e.contains("cannot be halved"), "{e}");
        assert!(unpack(&[0], 5).is_err());
        assert!(
            unpack(&[0b1100_0000], 3).is_err(),
            "stray bits after the last node"
        );
    }
}
