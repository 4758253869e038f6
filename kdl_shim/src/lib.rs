//! # kdl_shim
//!
//! Orocos KDL's forward kinematics (`ChainFkSolverPos_recursive`) and Jacobian
//! (`ChainJntToJacSolver`) for a chain built from URDF text by
//! `kdl_parser::treeFromString` and `KDL::Tree::getChain(root, tip)`, through a
//! small C++ shim and [`cxx`]. It is the reference the Rust kinematics of
//! `whole_body_servo` are checked against (parity tests, benchmarks, the
//! `parity` command).
//!
//! ```
//! use kdl_shim::KdlChain;
//! let urdf = r#"<robot name="r">
//!   <link name="a"/><link name="b"/>
//!   <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
//!     <origin xyz="0 0 1"/><axis xyz="0 0 1"/>
//!     <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
//! </robot>"#;
//! let mut chain = KdlChain::from_urdf_str(urdf, "a", "b").unwrap();
//! assert_eq!(chain.joint_names(), ["j"]);
//! let pose = chain.forward_kinematics(&[0.5]).unwrap();
//! assert_eq!(pose.position, [0.0, 0.0, 1.0]);
//! // Bad input is an error, not a crash.
//! assert!(KdlChain::from_urdf_str(urdf, "a", "nowhere").is_err());
//! assert!(chain.forward_kinematics(&[0.0, 0.0]).is_err());
//! ```
//!
//! Conventions are KDL's: metres and radians; poses and Jacobians are in the
//! chain's root frame; Jacobian columns are `[linear; angular]` twists with the
//! tip as reference point.

#![warn(missing_docs)]

use cxx::UniquePtr;

#[cxx::bridge(namespace = "kdl_shim")]
mod ffi {
    unsafe extern "C++" {
        include!("kdl_shim/include/shim.h");

        type KdlTree;
        type KdlChain;

        fn tree_from_urdf_string(urdf: &str) -> Result<UniquePtr<KdlTree>>;
        fn has_segment(self: &KdlTree, name: &str) -> bool;
        fn segment_count(self: &KdlTree) -> usize;
        fn chain_from_tree(tree: &KdlTree, root: &str, tip: &str) -> Result<UniquePtr<KdlChain>>;

        fn dof(self: &KdlChain) -> usize;
        #[rust_name = "chain_segment_count"]
        fn segment_count(self: &KdlChain) -> usize;
        fn joint_names(self: &KdlChain) -> Vec<String>;
        fn forward_kinematics(self: Pin<&mut KdlChain>, q: &[f64], out: &mut [f64]) -> i32;
        fn jacobian(self: Pin<&mut KdlChain>, q: &[f64], out: &mut [f64]) -> i32;
        fn fk_error_text(self: &KdlChain, code: i32) -> String;
        fn jacobian_error_text(self: &KdlChain, code: i32) -> String;
    }
}

/// What went wrong in a KDL call; every variant says which input was at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KdlError {
    /// The URDF file could not be read.
    #[error("cannot read URDF file {path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// `kdl_parser::treeFromString` failed (malformed XML or URDF).
    #[error("kdl_parser could not build a KDL tree: {message}")]
    Parse {
        /// The shim's message.
        message: String,
    },
    /// A link (KDL segment) that the tree does not contain.
    #[error("link '{link}' is not in the KDL tree ({segments} segments)")]
    UnknownLink {
        /// The name that was asked for.
        link: String,
        /// How many segments the tree has.
        segments: usize,
    },
    /// `KDL::Tree::getChain(root, tip)` failed although both links exist.
    #[error("KDL cannot make a chain from '{root}' to '{tip}': {message}")]
    Chain {
        /// Requested root link.
        root: String,
        /// Requested tip link.
        tip: String,
        /// The shim's message.
        message: String,
    },
    /// An argument of the wrong length.
    #[error("{what} has {given} values, the KDL chain needs {required}")]
    SizeMismatch {
        /// Which argument.
        what: &'static str,
        /// Its length.
        given: usize,
        /// The expected length.
        required: usize,
    },
    /// A KDL solver returned a negative error code.
    #[error("KDL {solver} returned error {code}: {message}")]
    Solver {
        /// `ChainFkSolverPos_recursive::JntToCart` or `ChainJntToJacSolver::JntToJac`.
        solver: &'static str,
        /// KDL's `SolverI` error code.
        code: i32,
        /// KDL's text for it (`strError`).
        message: String,
    },
}

/// A pose from [`KdlChain::forward_kinematics`], in the chain's root frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KdlPose {
    /// Tip origin (m).
    pub position: [f64; 3],
    /// Tip orientation as a rotation matrix, `rotation[row][column]`
    /// (columns are the tip's axes in the root frame).
    pub rotation: [[f64; 3]; 3],
}

/// A KDL chain with its FK and Jacobian solvers and the KDL `JntArray`,
/// `Frame` and `Jacobian` they fill, all allocated once at construction:
/// [`KdlChain::forward_kinematics`] and [`KdlChain::jacobian_into`] allocate
/// nothing on the Rust side and copy `q` in and the result out on the C++ side.
pub struct KdlChain {
    inner: UniquePtr<ffi::KdlChain>,
    root: String,
    tip: String,
    joint_names: Vec<String>,
}

impl std::fmt::Debug for KdlChain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KdlChain")
            .field("root", &self.root)
            .field("tip", &self.tip)
            .field("joint_names", &self.joint_names)
            .finish_non_exhaustive()
    }
}

impl KdlChain {
    /// Parses URDF text with kdl_parser and extracts the chain `root → tip`.
    ///
    /// Errors: [`KdlError::Parse`] when kdl_parser rejects the text,
    /// [`KdlError::UnknownLink`] when `root` or `tip` is not a link,
    /// [`KdlError::Chain`] when KDL cannot connect them.
    pub fn from_urdf_str(urdf: &str, root: &str, tip: &str) -> Result<Self, KdlError> {
        let tree = ffi::tree_from_urdf_string(urdf).map_err(|e| KdlError::Parse {
            message: e.what().to_owned(),
        })?;
        for link in [root, tip] {
            if !tree.has_segment(link) {
                return Err(KdlError::UnknownLink {
                    link: link.to_owned(),
                    segments: tree.segment_count(),
                });
            }
        }
        let inner = ffi::chain_from_tree(&tree, root, tip).map_err(|e| KdlError::Chain {
            root: root.to_owned(),
            tip: tip.to_owned(),
            message: e.what().to_owned(),
        })?;
        let joint_names = inner.joint_names();
        if joint_names.len() != inner.dof() {
            return Err(KdlError::Chain {
                root: root.to_owned(),
                tip: tip.to_owned(),
                message: format!(
                    "{} named movable joints but {} degrees of freedom",
                    joint_names.len(),
                    inner.dof()
                ),
            });
        }
        Ok(Self {
            inner,
            root: root.to_owned(),
            tip: tip.to_owned(),
            joint_names,
        })
    }

    /// Reads a URDF file and calls [`KdlChain::from_urdf_str`].
    pub fn from_urdf_file(
        path: impl AsRef<std::path::Path>,
        root: &str,
        tip: &str,
    ) -> Result<Self, KdlError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| KdlError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_urdf_str(&text, root, tip)
    }

    /// The chain's root link (the frame of all results).
    pub fn root(&self) -> &str {
        &self.root
    }

    /// The chain's tip link.
    pub fn tip(&self) -> &str {
        &self.tip
    }

    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.joint_names.len()
    }

    /// Number of KDL segments (one per URDF joint, fixed ones included).
    pub fn segment_count(&self) -> usize {
        self.inner.chain_segment_count()
    }

    /// The movable joints' names, root first: the order of `q`.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    fn check_q(&self, q: &[f64]) -> Result<(), KdlError> {
        if q.len() != self.dof() {
            return Err(KdlError::SizeMismatch {
                what: "joint positions",
                given: q.len(),
                required: self.dof(),
            });
        }
        Ok(())
    }

    /// The tip pose at `q` (rad or m, one per joint) by `ChainFkSolverPos_recursive::JntToCart`.
    pub fn forward_kinematics(&mut self, q: &[f64]) -> Result<KdlPose, KdlError> {
        self.check_q(q)?;
        let mut out = [0.0; 12];
        let code = self.inner.pin_mut().forward_kinematics(q, &mut out);
        if code < 0 {
            return Err(KdlError::Solver {
                solver: "ChainFkSolverPos_recursive::JntToCart",
                code,
                message: self.inner.fk_error_text(code),
            });
        }
        let r = |i: usize| [out[3 + 3 * i], out[4 + 3 * i], out[5 + 3 * i]];
        Ok(KdlPose {
            position: [out[0], out[1], out[2]],
            rotation: [r(0), r(1), r(2)],
        })
    }

    /// Writes the 6 × dof Jacobian at `q` into `out` (6 · dof values,
    /// column-major: `out[6 * j + r]` is row `r` of column `j`), by
    /// `ChainJntToJacSolver::JntToJac`. Allocates nothing.
    pub fn jacobian_into(&mut self, q: &[f64], out: &mut [f64]) -> Result<(), KdlError> {
        self.check_q(q)?;
        if out.len() != 6 * self.dof() {
            return Err(KdlError::SizeMismatch {
                what: "Jacobian output buffer",
                given: out.len(),
                required: 6 * self.dof(),
            });
        }
        let code = self.inner.pin_mut().jacobian(q, out);
        if code < 0 {
            return Err(KdlError::Solver {
                solver: "ChainJntToJacSolver::JntToJac",
                code,
                message: self.inner.jacobian_error_text(code),
            });
        }
        Ok(())
    }

    /// The 6 × dof Jacobian at `q`, column-major (see [`KdlChain::jacobian_into`]).
    pub fn jacobian(&mut self, q: &[f64]) -> Result<Vec<f64>, KdlError> {
        let mut out = vec![0.0; 6 * self.dof()];
        self.jacobian_into(q, &mut out)?;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO_LINK: &str = r#"<robot name="r">
      <link name="a"/><link name="b"/><link name="c"/>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="0 0 1"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
      <joint name="j2" type="prismatic"><parent link="b"/><child link="c"/>
        <origin xyz="1 0 0"/><axis xyz="1 0 0"/>
        <limit lower="0" upper="1" velocity="1" effort="1"/></joint>
    </robot>"#;

    #[test]
    fn jacobian_of_rotating_prismatic_arm() {
        let mut chain = KdlChain::from_urdf_str(TWO_LINK, "a", "c").unwrap();
        assert_eq!(chain.dof(), 2);
        let q = [std::f64::consts::FRAC_PI_2, 0.5];
        let pose = chain.forward_kinematics(&q).unwrap();
        // Tip at 1.5 m along +y after a quarter turn, 1 m up.
        assert!((pose.position[0]).abs() < 1e-15);
        assert!((pose.position[1] - 1.5).abs() < 1e-15);
        assert!((pose.position[2] - 1.0).abs() < 1e-15);
        let jac = chain.jacobian(&q).unwrap();
        // Column 0: z × (tip − joint) = z × (0, 1.5, 0) = (−1.5, 0, 0); angular z.
        let expected0 = [-1.5, 0.0, 0.0, 0.0, 0.0, 1.0];
        // Column 1: the prismatic axis (+y after the turn), no angular part.
        let expected1 = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        for (got, want) in jac.iter().zip(expected0.iter().chain(&expected1)) {
            assert!((got - want).abs() < 1e-15, "{jac:?}");
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(matches!(
            KdlChain::from_urdf_str("<robot", "a", "b"),
            Err(KdlError::Parse { .. })
        ));
        assert!(matches!(
            KdlChain::from_urdf_str(TWO_LINK, "a", "zz"),
            Err(KdlError::UnknownLink { link, .. }) if link == "zz"
        ));
        let mut chain = KdlChain::from_urdf_str(TWO_LINK, "a", "c").unwrap();
        assert!(matches!(
            chain.jacobian_into(&[0.0, 0.0], &mut [0.0; 6]),
            Err(KdlError::SizeMismatch { required: 12, .. })
        ));
        assert!(matches!(
            chain.forward_kinematics(&[0.0]),
            Err(KdlError::SizeMismatch { required: 2, .. })
        ));
    }
}
