"""Type stubs of the rlfd package (the compiled module rlfd._rlfd and the Python helpers)."""

from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = Union[npt.NDArray[np.float64], Sequence[float], Sequence[Sequence[float]], float]
"""float64 ndarrays must be C-contiguous; lists and numbers are converted to float64."""
Array = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
Frames = Sequence[Union["TaskFrame", Tuple[ArrayLike, ArrayLike]]]
InitName = Literal["kmeans", "time_bins", "time_bins_pbdlib"]
EmStatus = Literal["converged", "max_iterations", "degenerate"]
Policy = Literal["paper", "clik-only", "no-avoidance"]

MODES: Tuple[str, str, str, str]

# ----------------------------------------------------------------------------------------- mixtures

class GaussianMixture:
    """A mixture of K Gaussians in D dimensions with full covariances."""
    def __init__(self, priors: ArrayLike, means: ArrayLike, covariances: ArrayLike) -> None:
        """From priors (K,), means (K, D), covariances (K, D, D); ValueError unless valid."""
    @property
    def priors(self) -> Array: """Priors, (K,)."""
    @property
    def means(self) -> Array: """Means, (K, D)."""
    @property
    def covariances(self) -> Array: """Covariances, (K, D, D)."""
    @property
    def n_components(self) -> int: """K."""
    @property
    def dim(self) -> int: """D."""
    def log_likelihood(self, X: ArrayLike) -> float:
        """Total log-likelihood of the rows of X (n, D)."""

class TaskParameterizedGmm:
    """A TP-GMM: K components, each a prior and one frame-local Gaussian per task frame."""
    def __init__(self, priors: ArrayLike, means: ArrayLike, covariances: ArrayLike) -> None:
        """From priors (K,), means (K, P, D), covariances (K, P, D, D); ValueError unless valid."""
    @property
    def priors(self) -> Array: """Priors, (K,)."""
    @property
    def means(self) -> Array: """Frame-local means, (K, P, D)."""
    @property
    def covariances(self) -> Array: """Frame-local covariances, (K, P, D, D)."""
    @property
    def n_components(self) -> int: """K."""
    @property
    def n_frames(self) -> int: """P."""
    @property
    def dim(self) -> int: """D."""
    def frame_mixture(self, p: int) -> GaussianMixture:
        """Frame p's marginal as a GaussianMixture."""
    def product(self, frames: Frames) -> GaussianMixture:
        """The product of the frame Gaussians in the world for these frames (Eq. 4)."""
    def log_likelihood(self, frame_data: Sequence[ArrayLike]) -> float:
        """Total log-likelihood of frame data (one (n, D) array per frame)."""

class TaskFrame:
    """A task frame {A, b}: x_world = A x_local + b."""
    def __init__(self, A: ArrayLike, b: ArrayLike) -> None:
        """The frame {A, b}; ValueError unless A is square, invertible and finite."""
    @staticmethod
    def from_pose(position: ArrayLike, quaternion: ArrayLike) -> "TaskFrame":
        """The 8-D frame of a pose: A = blockdiag(1, R(q), L(q)), b = [0, p, 0]."""
    @property
    def A(self) -> Array: """Linear part, (D, D)."""
    @property
    def b(self) -> Array: """Offset, (D,)."""
    @property
    def dim(self) -> int: """D."""
    def to_local(self, X: ArrayLike) -> Array:
        """A^-1 (x - b) of the rows of X (n, D)."""
    def to_world(self, X: ArrayLike) -> Array:
        """A x + b of the rows of X (n, D)."""
    def inverse(self) -> "TaskFrame":
        """The inverse frame."""

def frame_data(demos: Sequence[ArrayLike], frames: Sequence[Frames]) -> List[Array]:
    """For each frame p, every demonstration's rows seen from its frame p; a list of P arrays (sum n_m, D)."""

# ----------------------------------------------------------------------------------------- EM and BIC

class GmmFit:
    """A GMM learned by EM and the numerical outcome of EM."""
    @property
    def model(self) -> GaussianMixture: """The mixture."""
    @property
    def status(self) -> EmStatus: """How EM ended."""
    @property
    def iterations(self) -> int: """M-steps performed."""
    @property
    def log_likelihood(self) -> float: """Total log-likelihood of the returned model."""
    @property
    def avg_log_likelihood(self) -> float: """log_likelihood / n_samples."""
    @property
    def log_likelihood_history(self) -> Array: """Average log-likelihood before each M-step."""
    @property
    def message(self) -> str: """What went wrong when status is 'degenerate'."""

class TpgmmFit:
    """A TP-GMM learned by EM and the numerical outcome of EM."""
    @property
    def model(self) -> TaskParameterizedGmm: """The TP-GMM."""
    @property
    def status(self) -> EmStatus: """How EM ended."""
    @property
    def iterations(self) -> int: """M-steps performed."""
    @property
    def log_likelihood(self) -> float: """Total log-likelihood of the returned model."""
    @property
    def avg_log_likelihood(self) -> float: """log_likelihood / n_samples."""
    @property
    def log_likelihood_history(self) -> Array: """Average log-likelihood before each M-step."""
    @property
    def message(self) -> str: """What went wrong when status is 'degenerate'."""

class _BicCurve:
    @property
    def best_n_components(self) -> int: """K of the lowest BIC."""
    @property
    def best_index(self) -> int: """Its index in the arrays below."""
    @property
    def n_components(self) -> npt.NDArray[np.int32]: """The K values swept."""
    @property
    def log_likelihood(self) -> Array: """Total log-likelihood per K."""
    @property
    def n_parameters(self) -> npt.NDArray[np.int64]: """Free parameters per K."""
    @property
    def bic(self) -> Array: """BIC per K."""
    @property
    def status(self) -> List[EmStatus]: """EM status per K."""
    @property
    def iterations(self) -> npt.NDArray[np.int32]: """EM iterations per K."""

class GmmSelection(_BicCurve):
    """A BIC sweep over K of GMMs."""
    @property
    def best(self) -> GmmFit: """The fit of lowest BIC."""

class TpgmmSelection(_BicCurve):
    """A BIC sweep over K of TP-GMMs."""
    @property
    def best(self) -> TpgmmFit: """The fit of lowest BIC."""

def fit_gmm(X: ArrayLike, n_components: Optional[int] = None, *, init: Union[InitName, GaussianMixture] = "kmeans",
            seed: int = 1, regularization: float = 1e-6, tolerance: float = 1e-4, min_iterations: int = 5,
            max_iterations: int = 200, kmeans_restarts: int = 3, time_column: int = 0,
            init_regularization: float = 1e-6) -> GmmFit:
    """A K-component GMM of the rows of X (n, D) by EM; releases the GIL."""
def fit_tpgmm(frame_data: Sequence[ArrayLike], n_components: Optional[int] = None, *,
              init: Union[InitName, TaskParameterizedGmm] = "kmeans", seed: int = 1, regularization: float = 1e-6,
              tolerance: float = 1e-4, min_iterations: int = 5, max_iterations: int = 200, kmeans_restarts: int = 3,
              time_column: int = 0, init_regularization: float = 1e-6) -> TpgmmFit:
    """A K-component TP-GMM of frame data (P arrays (n, D)) by EM; releases the GIL."""
def select_gmm_components(X: ArrayLike, k_min: int, k_max: int, *, init: InitName = "kmeans", seed: int = 1,
                          regularization: float = 1e-6, tolerance: float = 1e-4, min_iterations: int = 5,
                          max_iterations: int = 200, kmeans_restarts: int = 3, time_column: int = 0,
                          init_regularization: float = 1e-6) -> GmmSelection:
    """GMMs for K in [k_min, k_max], the lowest BIC kept."""
def select_tpgmm_components(frame_data: Sequence[ArrayLike], k_min: int, k_max: int, *, init: InitName = "kmeans",
                            seed: int = 1, regularization: float = 1e-6, tolerance: float = 1e-4,
                            min_iterations: int = 5, max_iterations: int = 200, kmeans_restarts: int = 3,
                            time_column: int = 0, init_regularization: float = 1e-6) -> TpgmmSelection:
    """TP-GMMs for K in [k_min, k_max], the lowest BIC kept."""
def mixture_num_parameters(n_components: int, dim: int, n_frames: int = 1) -> int:
    """(K-1) + K P (D + D(D+1)/2)."""
def bic(log_likelihood: float, n_parameters: int, n_samples: int) -> float:
    """-2 LL + n_parameters ln(n_samples)."""

# ----------------------------------------------------------------------------------------- GMR

class Gmr:
    """Gaussian mixture regression."""
    def __init__(self, model: GaussianMixture, input_dims: Sequence[int], output_dims: Sequence[int], *,
                 output_regularization: float = 0.0, quaternion_output: int = -1) -> None: ...
    @property
    def n_components(self) -> int: """K."""
    @property
    def input_dim(self) -> int: """Number of inputs."""
    @property
    def output_dim(self) -> int: """Number of outputs."""
    def predict(self, x: ArrayLike, *, derivative: bool = False, return_status: bool = False) -> Tuple[Any, ...]:
        """(mean, covariance[, dmean_dx][, status]) at one input or many (leading axis n)."""

class TpGmr:
    """TP-GMR: product of the frame Gaussians (Eq. 4), then GMR."""
    def __init__(self, model: TaskParameterizedGmm, input_dims: Sequence[int], output_dims: Sequence[int],
                 frames: Optional[Frames] = None, *, output_regularization: float = 0.0, quaternion_output: int = -1,
                 orthogonal_frames: bool = False, skip_negligible_components: bool = False) -> None: ...
    def set_frames(self, frames: Frames) -> Literal["ok", "invalid_frame", "degenerate"]:
        """New task frames; the product's status."""
    @property
    def n_frames(self) -> int: """P."""
    @property
    def input_dim(self) -> int: """Number of inputs."""
    @property
    def output_dim(self) -> int: """Number of outputs."""
    @property
    def product(self) -> GaussianMixture: """The world-frame product for the current frames."""
    def predict(self, x: ArrayLike, *, derivative: bool = False, return_status: bool = False) -> Tuple[Any, ...]:
        """(mean, covariance[, dmean_dx][, status]) at one input or many."""

# ----------------------------------------------------------------------------------------- DTW

class DtwResult:
    """Cost and optimal warping path."""
    cost: float
    @property
    def path(self) -> IntArray: """(L, 2) pairs (i_ref, j_query) from (0, 0) to (N-1, M-1)."""

class DtwReferenceChoice:
    """The reference choice of Eq. (3)."""
    used_symmetry: bool
    @property
    def reference(self) -> int: """argmin of similarity."""
    @property
    def similarity(self) -> Array: """sum_j DTW(i, j)."""
    @property
    def pairwise(self) -> Array: """DTW(i as reference, j), (n, n)."""

class DtwAlignment:
    """Demonstrations on the reference's time base."""
    @property
    def reference(self) -> int: """The reference."""
    @property
    def aligned(self) -> List[Array]: """(N_ref, D) per demonstration."""
    @property
    def paths(self) -> List[IntArray]: """(L, 2) per demonstration."""
    @property
    def costs(self) -> Array: """DTW(reference, demo) per demonstration."""

class DtwLearnedWeights:
    """The result of learn_dtw_weights."""
    iterations: int
    @property
    def status(self) -> Literal["converged", "max_iterations"]: """How the loop ended."""
    @property
    def reference(self) -> int: """The final reference."""
    @property
    def similarity(self) -> Array: """Eq. (3) scores of the last round."""
    @property
    def alpha(self) -> Array: """Position weight per reference sample."""
    @property
    def beta(self) -> Array: """Orientation weight per reference sample."""
    @property
    def aligned(self) -> List[Array]: """(N_ref, 8) per demonstration."""
    @property
    def paths(self) -> List[IntArray]: """The last round's paths."""
    @property
    def history(self) -> List[Dict[str, Any]]: """One dict per round."""

def dtw(reference: ArrayLike, query: ArrayLike, *, weights: Optional[ArrayLike] = None, band: Optional[int] = None,
        widen_band: bool = True) -> DtwResult:
    """DTW with the weighted Euclidean local cost; releases the GIL."""
def dtw_pose(reference: ArrayLike, query: ArrayLike, *, alpha: ArrayLike = 0.5, beta: ArrayLike = 0.5,
             band: Optional[int] = None, widen_band: bool = True) -> DtwResult:
    """DTW of (n, 8) pose sequences with the cost of Eq. (1); releases the GIL."""
def select_reference(demos: Sequence[ArrayLike], *, weights: Optional[ArrayLike] = None, band: Optional[int] = None,
                     widen_band: bool = True, num_threads: int = 0) -> DtwReferenceChoice:
    """Reference choice, Eq. (3), Euclidean cost."""
def select_reference_pose(demos: Sequence[ArrayLike], *, alpha: Union[None, ArrayLike, Sequence[ArrayLike]] = None,
                          beta: Union[None, ArrayLike, Sequence[ArrayLike]] = None, band: Optional[int] = None,
                          widen_band: bool = True, num_threads: int = 0) -> DtwReferenceChoice:
    """Reference choice, Eq. (3), pose cost of Eq. (1)."""
def align(demos: Sequence[ArrayLike], reference: int, *, weights: Optional[ArrayLike] = None, time_column: int = -1,
          quaternion_column: int = -1, band: Optional[int] = None, widen_band: bool = True,
          num_threads: int = 0) -> DtwAlignment:
    """Every demonstration aligned onto demos[reference], Euclidean cost."""
def align_pose(demos: Sequence[ArrayLike], reference: int, *, alpha: ArrayLike = 0.5, beta: ArrayLike = 0.5,
               band: Optional[int] = None, widen_band: bool = True, num_threads: int = 0) -> DtwAlignment:
    """Every pose demonstration aligned onto demos[reference], cost of Eq. (1)."""
def warp_to_reference(reference: ArrayLike, demo: ArrayLike, path: Any, *, time_column: int = -1,
                      quaternion_column: int = -1) -> Array:
    """demo warped onto the reference's time base along path."""
def learn_dtw_weights(demos: Sequence[ArrayLike], *, n_components: int = 5, max_iterations: int = 10,
                      weight_tolerance: float = 1e-3, regularization: float = 1e-6, band: Optional[int] = None,
                      widen_band: bool = True, num_threads: int = 0) -> DtwLearnedWeights:
    """The learned-weights loop, Eqs. (1)-(3) iterated; releases the GIL."""

# ----------------------------------------------------------------------------------------- robot and safety

class ArmKinematics:
    """Forward kinematics of one configuration."""
    @property
    def position(self) -> Array: """Tool point, (3,)."""
    @property
    def rotation(self) -> Array: """Tool orientation, (3, 3)."""
    @property
    def quaternion(self) -> Array: """Tool orientation (w, x, y, z), w >= 0."""
    @property
    def frame_positions(self) -> Array: """DH frames 0..7, (8, 3)."""
    @property
    def frame_rotations(self) -> Array: """DH frames 0..7, (8, 3, 3)."""

class YumiArm:
    """An ABB YuMi arm; joint order PHYSICAL (joint_1, joint_2, joint_7, joint_3, ..., joint_6)."""
    arm: str
    geometry: str
    tool: str
    def __init__(self, arm: Literal["left", "right"] = "left", *, geometry: Literal["urdf", "abb"] = "urdf",
                 tool: Literal["tcp", "tool0"] = "tcp") -> None: ...
    @property
    def dof(self) -> int: """7."""
    def fk(self, q: ArrayLike) -> ArmKinematics: """Forward kinematics."""
    def tool_jacobian(self, q: ArrayLike) -> Array: """(6, 7), base frame."""
    def capsules(self, q: ArrayLike) -> Array: """(8, 7) [a, b, radius] per capsule, base frame."""
    def capsule_velocities(self, q: ArrayLike, qdot: ArrayLike) -> Array: """(8, 6) [velocity of a, omega]."""
    @property
    def capsule_frames(self) -> List[int]: """DH frame of each capsule."""
    @property
    def q_min(self) -> Array: """Lower limits [rad]."""
    @property
    def q_max(self) -> Array: """Upper limits [rad]."""
    @property
    def qd_max(self) -> Array: """Speed limits [rad/s]."""
    def within_limits(self, q: ArrayLike) -> bool: """q_min <= q <= q_max."""

class LinkEsf:
    """ESF of a link capsule against an obstacle (Eqs. 8-11)."""
    esf: float
    s: float
    distance: float
    @property
    def point(self) -> Array: """The minimising axis point S."""
    @property
    def point_velocity(self) -> Array: """Its velocity."""
    @property
    def gradient(self) -> Array: """dESF/dx at S."""
    @property
    def status(self) -> Literal["ok", "penetration", "coincident"]: """What the value means."""

class PointEsf:
    """ESF of a robot point against an obstacle (Eqs. 5-7)."""
    esf: float
    distance: float
    @property
    def gradient(self) -> Array: """dESF/d(point)."""
    @property
    def status(self) -> Literal["ok", "penetration", "coincident"]: """What the value means."""

def link_esf(a: ArrayLike, b: ArrayLike, radius: float, obstacle_center: ArrayLike, obstacle_radius: float, *,
             obstacle_velocity: ArrayLike = ..., velocity_a: ArrayLike = ..., omega: ArrayLike = ...,
             alpha: float = 0.03) -> LinkEsf:
    """Exact minimum of the ESF over the capsule axis a-b."""
def point_esf(point: ArrayLike, point_velocity: ArrayLike, point_radius: float, obstacle_center: ArrayLike,
              obstacle_radius: float, *, obstacle_velocity: ArrayLike = ..., alpha: float = 0.03) -> PointEsf:
    """The ESF of one point."""

# ----------------------------------------------------------------------------------------- control

class ControlCommand:
    """What one step commanded and saw."""
    k: float
    esf_min: float
    esf_min_exact: bool
    closest_capsule: int
    closest_obstacle: int
    closest_distance: float
    tube_reset: bool
    outside_tube: bool
    damping: float
    sigma_min: float
    velocity_scale: float
    acceleration_scale: float
    position_limited_joints: int
    @property
    def qdot(self) -> Array: """Joint velocity command, (7,)."""
    @property
    def mode(self) -> Literal["task", "null_space", "variant", "stop"]: """Row of the k table."""
    @property
    def mode_index(self) -> int: """0..3."""
    @property
    def status(self) -> str: """'ok' or what went wrong."""
    @property
    def target_position(self) -> Array: """x_n, (3,)."""
    @property
    def target_orientation(self) -> Array: """q_n, (4,)."""
    @property
    def target_covariance(self) -> Array: """Sigma_n, (7, 7)."""
    @property
    def tube_violation(self) -> Array: """(4,); > 1 is outside the tube."""
    @property
    def tool_position(self) -> Array: """FK of q, (3,)."""
    @property
    def tool_orientation(self) -> Array: """FK of q, (4,)."""
    @property
    def pose_error(self) -> Array: """(6,)."""

class ReactiveController:
    """The reactive controller of the YuMi arm (Eqs. 4-17)."""
    arm: str
    def __init__(self, model: TaskParameterizedGmm, frames: Optional[Frames] = None, *,
                 arm: Literal["left", "right"] = "left", policy: Policy = ..., gain_position: float = ...,
                 gain_orientation: float = ..., feed_forward: bool = ..., damping_max: float = ...,
                 singular_threshold: float = ..., max_correction_speed: float = ...,
                 max_correction_rate: float = ..., rho0: float = ..., rho1: float = ..., tube_lambda: float = ...,
                 recovery_time: float = ..., on_contact: Literal["stop", "evade"] = ..., alpha: float = ...,
                 eta: float = ..., k_v: float = ..., exact_all_pairs: bool = ..., obstacle_capacity: int = ...,
                 attached_capsule_capacity: int = ..., velocity_limit_scale: float = ..., joint_acceleration_limit: float = ...,
                 model_time_rate: float = ...,
                 output_regularization: float = ..., skip_negligible_components: bool = ...,
                 keep_orientation: bool = ..., saturate_joint_limits: bool = ...,
                 rigid_frames: bool = ...) -> None: ...
    def update_frames(self, frames: Frames) -> Literal["ok", "degenerate_product", "invalid_frame"]:
        """New task frames."""
    def step(self, t: float, q: ArrayLike, obstacles: Optional[ArrayLike] = None, dt: float = 0.001, *,
             qdot_measured: Optional[ArrayLike] = None) -> ControlCommand:
        """One control cycle."""
    def attach_capsule(self, p0_tool: ArrayLike, p1_tool: ArrayLike, radius: float) -> int:
        """Attaches a capsule to the tool; its index."""
    def detach_all(self) -> None: """Removes the attached capsules."""
    @property
    def n_attached(self) -> int: """Attached capsules."""
    def reset(self) -> None: """Forgets the state between trials."""
    def set_time_rate(self, rate: float) -> None:
        """The caller's model-time rate from the next step on (scales the feed-forward); ValueError unless finite, >= 0."""
    @property
    def time_rate(self) -> float: """The rate of set_time_rate (1 by default)."""
    @property
    def n_frames(self) -> int: """P."""
    @property
    def settings(self) -> Dict[str, Any]: """The settings in force."""

class Simulation:
    """Per-cycle records of a closed-loop run."""
    cycles: int
    @property
    def t(self) -> Array: """(cycles,)."""
    @property
    def q(self) -> Array: """(cycles, 7)."""
    @property
    def qdot(self) -> Array: """(cycles, 7)."""
    @property
    def tool_position(self) -> Array: """(cycles, 3)."""
    @property
    def tool_orientation(self) -> Array: """(cycles, 4)."""
    @property
    def target_position(self) -> Array: """(cycles, 3)."""
    @property
    def mode(self) -> npt.NDArray[np.int8]: """0 task, 1 null_space, 2 variant, 3 stop."""
    @property
    def k(self) -> Array: """(cycles,)."""
    @property
    def esf_min(self) -> Array: """(cycles,)."""
    @property
    def closest_capsule(self) -> npt.NDArray[np.int32]: """(cycles,)."""
    @property
    def closest_obstacle(self) -> npt.NDArray[np.int32]: """(cycles,)."""
    @property
    def clearance(self) -> Array: """(cycles,)."""
    @property
    def status(self) -> npt.NDArray[np.int32]: """(cycles,)."""
    @property
    def step_time_us(self) -> Array: """(cycles,)."""
    @property
    def summary(self) -> Dict[str, Any]: """The summary of `rlfd simulate`."""

def cycle_count(duration: float, dt: float) -> int:
    """duration / dt, the nearest whole number within 1e-9, else rounded down."""
def obstacles_from_waypoints(waypoints: ArrayLike, times: ArrayLike) -> Array:
    """(len(times), n_ids, 7) obstacle states from [t, id, x, y, z, radius] waypoints."""
def simulate(model: TaskParameterizedGmm, frames: Frames, q0: ArrayLike, *, dt: float, duration: Optional[float] = None,
             cycles: Optional[int] = None, obstacles: Optional[ArrayLike] = None, arm: Literal["left", "right"] = "left",
             attached_capsules: Optional[Sequence[Tuple[ArrayLike, ArrayLike, float]]] = None,
             **settings: Any) -> Simulation:
    """A closed-loop kinematic run with the ReactiveController; releases the GIL."""

# ----------------------------------------------------------------------------------------- model files

def save_model(path: str, model: Union[GaussianMixture, TaskParameterizedGmm], *, columns: Optional[Sequence[str]] = None,
               input_dims: Sequence[int] = ..., input_range: Optional[ArrayLike] = None,
               frame_layout: Optional[Literal["none", "affine", "pose"]] = None, regularization: float = 0.0) -> None:
    """Writes the library's model file."""
@overload
def load_model(path: str) -> Union[GaussianMixture, TaskParameterizedGmm]: ...
@overload
def load_model(path: str, *, return_settings: Literal[True]) -> Tuple[Union[GaussianMixture, TaskParameterizedGmm], Dict[str, Any]]: ...
