//! A validated grasp problem: contacts, object centre of mass, contact model, motion model.
//! Everything that reaches the LP went through [`GraspProblemBuilder::build`].

use nalgebra::{DMatrix, Matrix6x3, Vector3};

use crate::contact_frame::ContactFrame;
use crate::error::{GraspError, check_finite, check_positive};
use crate::friction::{Friction, FrictionPyramid};
use crate::grasp_matrix::{PLANAR_ROWS, grasp_matrix_block};
use crate::virtual_frame::VirtualFrame;

/// Most contacts a problem may have (the Allegro hand has four fingers; a margin is kept).
pub const MAX_CONTACTS: usize = 8;

/// Default distance (m) below which two contacts count as coincident.
pub const DEFAULT_MIN_CONTACT_SEPARATION: f64 = 1e-6;

/// Which object motions the grasp must resist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotionModel {
    /// Object moves in the virtual frame's x_v-y_v plane: wrench (f_x, f_y, m_z), as in the paper.
    Planar,
    /// Full 3-D motion: 6-D wrench (the four-finger variant).
    Spatial,
}

impl MotionModel {
    /// Number of wrench components (rows of G): 3 or 6.
    pub fn wrench_dim(self) -> usize {
        match self {
            Self::Planar => 3,
            Self::Spatial => 6,
        }
    }
}

/// A validated grasp problem.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspProblem {
    contacts: Vec<ContactFrame>,
    com: Vector3<f64>,
    friction: Friction,
    pyramid: FrictionPyramid,
    motion: MotionModel,
    virtual_frame: VirtualFrame,
}

/// Builder for [`GraspProblem`]; all checks happen in [`GraspProblemBuilder::build`].
#[derive(Debug, Clone)]
pub struct GraspProblemBuilder {
    contacts: Vec<ContactFrame>,
    com: Vector3<f64>,
    friction: Friction,
    pyramid: FrictionPyramid,
    motion: MotionModel,
    plane_normal: Option<Vector3<f64>>,
    min_separation: f64,
    require_normals_toward_com: bool,
}

impl GraspProblem {
    /// Start a planar problem (object motion in a plane, 3 wrench components).
    pub fn planar(
        contacts: Vec<ContactFrame>,
        com: Vector3<f64>,
        friction: Friction,
    ) -> GraspProblemBuilder {
        GraspProblemBuilder::new(contacts, com, friction, MotionModel::Planar)
    }

    /// Start a spatial problem (6 wrench components).
    pub fn spatial(
        contacts: Vec<ContactFrame>,
        com: Vector3<f64>,
        friction: Friction,
    ) -> GraspProblemBuilder {
        GraspProblemBuilder::new(contacts, com, friction, MotionModel::Spatial)
    }

    /// The contacts, in input order.
    pub fn contacts(&self) -> &[ContactFrame] {
        &self.contacts
    }

    /// n_f, the number of contacts.
    pub fn n_contacts(&self) -> usize {
        self.contacts.len()
    }

    /// Object centre of mass (hand frame).
    pub fn com(&self) -> Vector3<f64> {
        self.com
    }

    /// Contact friction model.
    pub fn friction(&self) -> Friction {
        self.friction
    }

    /// Friction-cone linearisation.
    pub fn pyramid(&self) -> FrictionPyramid {
        self.pyramid
    }

    /// Planar or spatial.
    pub fn motion(&self) -> MotionModel {
        self.motion
    }

    /// The virtual frame of ref. \[47\] used for G.
    pub fn virtual_frame(&self) -> &VirtualFrame {
        &self.virtual_frame
    }

    /// Rows of G: 3 (planar) or 6 (spatial).
    pub fn wrench_dim(&self) -> usize {
        self.motion.wrench_dim()
    }

    /// Spatial 6×3 block G_i of contact i (planar G_i is its rows f_x, f_y, m_z).
    pub fn grasp_matrix_block(&self, i: usize) -> Result<Matrix6x3<f64>, GraspError> {
        let c = self
            .contacts
            .get(i)
            .ok_or(GraspError::ContactIndexOutOfRange {
                index: i,
                count: self.contacts.len(),
            })?;
        Ok(grasp_matrix_block(c, &self.virtual_frame, &self.com))
    }

    /// G ∈ R^{d×3n_f} (d = 3 planar, 6 spatial), freshly allocated.
    pub fn grasp_matrix(&self) -> DMatrix<f64> {
        let mut g = DMatrix::zeros(self.wrench_dim(), 3 * self.n_contacts());
        self.fill_grasp_matrix(&mut g);
        g
    }

    /// F = diag(F_1, …, F_{n_f}) ∈ R^{m n_f × 3n_f}, freshly allocated.
    pub fn friction_matrix(&self) -> DMatrix<f64> {
        let m = self.pyramid.facets();
        let mut f = DMatrix::zeros(m * self.n_contacts(), 3 * self.n_contacts());
        self.fill_friction_matrix(&mut f);
        f
    }

    /// Write G into a preallocated matrix of shape (wrench_dim, 3 n_f).
    pub(crate) fn fill_grasp_matrix(&self, g: &mut DMatrix<f64>) {
        debug_assert_eq!(g.shape(), (self.wrench_dim(), 3 * self.n_contacts()));
        for (i, c) in self.contacts.iter().enumerate() {
            let block = grasp_matrix_block(c, &self.virtual_frame, &self.com);
            match self.motion {
                MotionModel::Spatial => g.fixed_view_mut::<6, 3>(0, 3 * i).copy_from(&block),
                MotionModel::Planar => {
                    for (row, &src) in PLANAR_ROWS.iter().enumerate() {
                        g.fixed_view_mut::<1, 3>(row, 3 * i)
                            .copy_from(&block.row(src));
                    }
                }
            }
        }
    }

    /// Write F into a preallocated matrix of shape (m n_f, 3 n_f).
    pub(crate) fn fill_friction_matrix(&self, f: &mut DMatrix<f64>) {
        let m = self.pyramid.facets();
        debug_assert_eq!(f.shape(), (m * self.n_contacts(), 3 * self.n_contacts()));
        f.fill(0.0);
        let mu = self.friction.mu();
        for i in 0..self.n_contacts() {
            for k in 0..m {
                f.fixed_view_mut::<1, 3>(m * i + k, 3 * i)
                    .copy_from(&self.pyramid.row(k, mu).transpose());
            }
        }
    }
}

impl GraspProblemBuilder {
    fn new(
        contacts: Vec<ContactFrame>,
        com: Vector3<f64>,
        friction: Friction,
        motion: MotionModel,
    ) -> Self {
        Self {
            contacts,
            com,
            friction,
            pyramid: FrictionPyramid::default(),
            motion,
            plane_normal: None,
            min_separation: DEFAULT_MIN_CONTACT_SEPARATION,
            require_normals_toward_com: true,
        }
    }

    /// Use this friction-cone linearisation (default: 4 facets).
    pub fn pyramid(mut self, pyramid: FrictionPyramid) -> Self {
        self.pyramid = pyramid;
        self
    }

    /// Give z_v (normal of the plane of motion) instead of fitting it to the contacts.
    pub fn plane_normal(mut self, normal: Vector3<f64>) -> Self {
        self.plane_normal = Some(normal);
        self
    }

    /// Distance below which two contacts are rejected as coincident (default 1e-6 m).
    pub fn min_contact_separation(mut self, distance: f64) -> Self {
        self.min_separation = distance;
        self
    }

    /// By default every normal must satisfy n̂_i·(com − p_i) > 0, which holds for any convex
    /// object (it lies on the inner side of its tangent plane). Call this for non-convex
    /// objects where the check would reject valid contacts.
    pub fn allow_normals_away_from_com(mut self) -> Self {
        self.require_normals_toward_com = false;
        self
    }

    /// Validate and build.
    pub fn build(self) -> Result<GraspProblem, GraspError> {
        let n = self.contacts.len();
        if n < 2 {
            return Err(GraspError::TooFewContacts { got: n });
        }
        if n > MAX_CONTACTS {
            return Err(GraspError::TooManyContacts {
                got: n,
                max: MAX_CONTACTS,
            });
        }
        check_finite(self.com.as_slice(), || "object centre of mass".into())?;
        let min_separation = check_positive(self.min_separation, "minimum contact separation")?;
        for a in 0..n {
            for b in a + 1..n {
                let distance = (self.contacts[a].position() - self.contacts[b].position()).norm();
                if distance < min_separation {
                    return Err(GraspError::CoincidentContacts {
                        a,
                        b,
                        distance,
                        min_separation,
                    });
                }
            }
        }
        if self.require_normals_toward_com {
            for (i, c) in self.contacts.iter().enumerate() {
                let dot = c.normal().dot(&(self.com - c.position()));
                if dot <= 0.0 {
                    return Err(GraspError::NormalAwayFromObject { contact: i, dot });
                }
            }
        }
        let positions: Vec<Vector3<f64>> =
            self.contacts.iter().map(ContactFrame::position).collect();
        let virtual_frame = match self.plane_normal {
            Some(normal) => VirtualFrame::with_plane_normal(&positions, normal)?,
            None => VirtualFrame::from_contacts(&positions)?,
        };
        if self.motion == MotionModel::Planar && !virtual_frame.has_plane() {
            return Err(GraspError::PlaneUndetermined);
        }
        Ok(GraspProblem {
            contacts: self.contacts,
            com: self.com,
            friction: self.friction,
            pyramid: self.pyramid,
            motion: self.motion,
            virtual_frame,
        })
    }
}
