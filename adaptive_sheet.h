/* adaptive_sheet.h - v0.1 - adaptively refined mass/spring sheets, in one C99 header.

   Implements "Adaptive Refinement of Mass/Spring Simulations" (Hutchinson, Preston and Hewitt,
   Eurographics Workshop on Computer Animation and Simulation, 1996): a cloth-like sheet is a grid
   of masses joined by damped springs; where the sheet creases, the simulation backs up one
   sub-step, activates 8 finer masses around the crease and re-runs the sub-step.

   Do this:
       #define ADAPTIVE_SHEET_IMPLEMENTATION
   before you include this file in *one* C or C++ file to create the implementation.

   QUICK START
       ash_desc d = ash_desc_default();          // a 10 x 10 cloth; ash_desc_paper(): the paper's
       ash_sheet *sheet;
       if (ash_create(&d, &sheet) != ASH_OK) ...;
       ash_clamp(sheet, 0, 0, NULL, NULL);       // pin a corner where it is
       for (int i = 0; i < 100; i++)
           if (ash_step(sheet) != ASH_OK) puts(ash_last_error(sheet));
       ash_mesh m; ash_get_mesh(sheet, &m);      // crack-free triangles, normals, uv, levels
       ... upload m.positions, m.normals, m.indices ...
       ash_mesh_free(sheet, &m);
       ash_destroy(sheet);

   CONFIGURATION (define before the implementation; each defaults as shown)
       ASH_REAL          storage type of positions and velocities            (double)
       ASH_ACCUM         0 long double, 1 double, 2 float, 3 compensated     (0)
                         double (Neumaier): the type in which the paper's rule sums
                         the forces on a mass (its level's springs, then gravity, drag
                         and the external force) before dividing by its mass, in every
                         integrator (ash__accel, ash__accel_fast). The consistent rule
                         uses it for bending only: its spring forces are scattered into
                         ash_real arrays (g->fx, fy, fz) in spring order and gravity,
                         drag and the external force are added in double
                         (ash__consistent_force), so without bending its results are
                         the same for all four (the determinism table shows it). Both
                         rules gather each mass's bending pairs in this type
                         (ash__bend_force)
       ASH_NO_SIMD       the paper rule's spring pass without its SSE2 kernel,    (off)
                         the portable loop only (the same bits; the tests build both)
       ASH_MALLOC/ASH_FREE  default allocator when the desc gives none; define both or neither
       ASH_ASSERT        internal consistency checks                          (assert)
       ASH_STATIC        make every public function static
       ASH_USE_CCD       collide with convex hulls through libccd            (off)
       ASH_USE_CHOLMOD   implicit Euler's sparse solves through CHOLMOD; link    (off)
                         -lcholmod, include <suitesparse/cholmod.h>. Without it the
                         implicit integrator still works through a built-in conjugate
                         gradient (slower on large or refined sheets; the same results
                         within the solvers' tolerance)

   UNITS  metres, kilograms, seconds, newtons; angles in degrees at the API.

   THE MODEL (Sections 3 and 4 of the paper)
     A level-0 grid of nx x ny masses spans size_x x size_y metres; every mass is joined to its
     8 grid neighbours by springs (horizontal, vertical, both diagonals). A spring pulls with
     k * extension + c * rate of extension along its direction (Section 6).

     Levels. Level l has spacing h / 2^l. A mass "at level l" feels only the springs of the
     level-l lattice through it and feels them only on the sub-steps of level l (every T / 2^l
     of a step T), moving at its last velocity in between (Section 4.1). Refining a mass p at
     level l (the split condition below) activates the 8 level-(l+1) lattice points around p
     and raises p to level l+1 (Figure 3).

     The refinement rules (desc.rule):
       ASH_RULE_PAPER       every particle has the same mass m = M / (nx ny); a level-l spring
                            has stiffness 2^l k and dashpot 2^l c (the paper doubles stiffness
                            per level; we scale the dashpot with it so each level keeps the time
                            constant c / k). A refined region carries 4^l times the mass per
                            area of an unrefined one and 2^l times its stretch stiffness: this is
                            the paper's rule (ash_desc_paper), measured by make bench.
       ASH_RULE_CONSISTENT  the sheet keeps its mass per area and stretch stiffness however far
                            it refines, and its forces are reciprocal. Derivation: a sheet of
                            width W strained by e carries (W / h) parallel springs each pulling
                            k e h, a force W k e that does not depend on the spacing h; so a 2D
                            network keeps its stretch stiffness when k is the same at every
                            level. Mass per area is kept by giving each mass its lumped share of
                            the area of the adaptive mesh (each leaf cell gives a quarter of its
                            area to each corner; a corner that is not a mass passes its share to
                            the two or four masses it is interpolated from), so masses quarter per
                            level and the total is always exactly M. The springs are those of the
                            leaf cells (two diagonals each; edges cut at every neighbour's
                            corner, so every piece of sheet is spanned once); a spring end that is
                            not a mass passes its force to the masses it is interpolated from, so
                            every force has its reaction and the forces are the gradient of one
                            elastic energy. Under forward Euler all masses move at the finest
                            sub-step (one rate); under symplectic Euler each spring fires at its
                            own level's sub-step (Multirate, below). omega^2 = k / m grows 4x
                            per level and the sub-step halves, so omega dt is the same at every
                            level. A dashpot of fixed c would damp
                            the finest modes at a rate that grows 4x per level, which explicit
                            Euler can follow only with dt ~ h^2; a level-m spring uses c / 2^m so
                            the damping time constant shrinks with the sub-step. Refinement events
                            conserve linear momentum: after masses are re-lumped the velocities
                            of the masses whose mass changed get one common correction.

     Bending (desc.bending = B, rigidity per unit width, N m; 0: none, the paper's membrane).
     A membrane has no length scale, so it folds as sharply as its grid at every level and the
     split test can never be met; a cloth's rigidity gives its folds a size, the bending length
     c = (B / w)^(1/3) (w its weight per area; 1-5 cm for most fabrics), and once the lattice
     resolves c the opposite-spring angle halves per level. The energy is a plate's with no
     Poisson effect, B/2 (|x_uu|^2 + 2 |x_uv|^2 + |x_vv|^2) per area, which for a cloth that does
     not stretch is B/2 (k1^2 + k2^2): the same for a fold in any direction, zero for a rigid
     motion, exactly quadratic in the positions. Each mass takes the three second differences
     of its level's lattice, weighted by its lumped area; a stencil point that is not a mass is
     read through a cubic prolongation from the masses (so a level border does not count the
     coarse cell's chord as a kink). A sheet bent to curvature k stores B k^2 A / 2 at every level
     and under any refinement, to the coarsest level's discretisation error (-(k h)^2 / 6). The
     forces are the energy's exact gradient, stored as pairs acting along the line between two
     masses: linear and angular momentum are kept, under both rules and every integrator
     (implicit Euler takes bending's constant Jacobian exactly). Section >>bending has the
     derivation, the edge rule and the choice against dihedral-angle bending.

     Multirate (the consistent rule under symplectic Euler). Every spring and bending pair
     fires at the sub-step of its own level (a bending pair at the finer of its masses' spring
     levels) and gives its masses equal and opposite impulses; every mass moves on at its
     velocity each finest tick and feels gravity, drag and the external force at the sub-step of
     the finest element it is in. This is an asynchronous variational integrator on a regular
     schedule (Lew, Marsden, Ortiz and West 2003): linear momentum is kept to round-off, energy
     stays bounded where every element is inside its own level's bound, and a step costs each
     spring its own rate, sum over levels of springs at l x 2^l, not the finest rate for all.

     Wind (desc.wind_drag, desc.wind_lift > 0; section >>wind). Air of density air_density
     moving at desc.wind (or desc.wind_fn(t, x) for gusts) pushes each triangle of the surface
     (each leaf cell cut along both diagonals) with pressure drag along its normal,
     rho C_d A |u| (u.n) / 2, and lift across the flow, u the wind relative to the triangle; the
     force goes to the corners by area, as mass does, so a sheet in wind behaves the same at
     every refinement. In still air the same terms are quadratic air resistance. It is
     evaluated once per level-0 sub-step (implicit: per step) and is in the stability bound at
     |desc.wind| (not at the gusts' speed).

     Self-collision (desc.self_collision; section >>self). The sheet's layers stay
     desc.thickness apart and never pass through each other. desc.self_passes times a step (at
     level-0 sub-step ends; implicit: every step) the surface of ash_get_mesh, each vertex a mix
     of masses, is swept from where it was at the last pass: vertex-triangle and edge-edge
     pairs nearer than the thickness are pushed apart with Coulomb friction between them
     (desc.self_friction); pairs whose paths meet (the roots of the cubic of coplanarity) have
     their approach removed; what still meets moves in impact zones (Provot; Bridson, Fedkiw and
     Anderson 2002), which grow until nothing does. Every response is an impulse between the
     two sides, so linear momentum is kept. Refinement does not move the surface (a new mass
     starts on the old triangles, and a leaf fans round the middle of its diagonal), so a
     sheet without crossings keeps none; coarsening keeps a patch near another layer.

     Pins. ash_clamp holds a level-0 mass; ash_pin holds any active point (by its index in
     ash_get_view, or found by (u, v) with ash_find_point) where it is or on a path;
     ash_pin_to_body attaches one to a body at an offset. Coarsening never removes a pinned
     point.

     Budget (desc.max_points, desc.step_budget). A game bounds a step's cost: past the cap on
     active points, or once the step has run step_budget seconds, the split candidates wait
     (thin-feature candidates first, then the largest crease above its tolerance, while room
     lasts) and the step's coarsening removes calm patches after one calm step instead of
     coarsen_steps; ash_stats.deferred and budget_bound say when it happened. A time budget
     depends on the machine's speed, so its runs are not reproducible; a point cap is.

     Split condition (Section 3.1). At a mass at level l, for each pair of opposite springs
     (left/right, down/up, both diagonal pairs) the angle by which they deviate from a straight
     line, in either direction, is compared with split_angle + l * split_angle_step; above it and
     below max_level, the mass is refined. The check runs on the sub-steps of the mass's level.

     Backing up (Section 4.2). A sub-step reads the state at its start from one buffer and writes
     the new state into another. A split found after the sub-step "backs up" the crease point and
     the active lattice neighbours that affect it to the start of that sub-step, activates the new
     masses with positions and velocities interpolated (averaged) from the level below at that
     instant, and re-runs the sub-step for that set. (Because forces are computed from the start
     state, re-running the neighbours reproduces their sub-step exactly; we do it as the paper
     does, and count it.) If the refinement makes a level finer than any before, the sub-step
     shrinks, so the whole sub-step is re-run for every active mass at the new size.

     Coarsening (on in ash_desc_default, off in ash_desc_paper). The paper's Conclusions ask for an
     unsplitting system that removes masses "only where planarity is likely to be sufficient
     for more than a few steps". A patch is a mass p raised to level l (above the level its
     grid position is born at) with the 8 level-l points around it. At the end of every step
     a patch that is a leaf (each of its points that no other patch needs is at level l) and
     flat (every opposite-spring angle at p on the level-l and level-(l-1) lattices and at its
     level-l points is below U + l dS, U + (l-1) dS on the coarser one) counts one more calm
     step; any other step resets its count. After coarsen_steps calm steps the patch is
     removed: p drops to level l-1 and the points no other patch needs become virtual. As
     U < S, the split condition cannot fire at once on the coarse lattice: S - U is the
     hysteresis in angle, coarsen_steps the hysteresis in time. Thrash guard: a patch refined
     again within coarsen_steps steps of its removal counts a thrash cycle (ash_stats), and its
     window doubles (at most 2^8 times), so a cycle cannot repeat at the same rate.
     Look-ahead. Calm is not enough where a crease is on its way: a sheet draping into a cup
     or over a pole is flat at a patch for coarsen_steps steps and folds there a few steps
     after the patch has gone. So a calm patch is removed only if it would also pass the split
     test (S + l dS, not U) with every active mass carried on at its velocity for
     coarsen_lookahead steps. Uniform motion and gravity do not bend the sheet, so this
     extrapolates the bending under way. The default (10 steps) is tuned on the adaptive
     example scenes: the shortest look-ahead that leaves them without thrash cycles, while a
     longer one keeps patches that could go (tools/bench/results/MODEL_NOTES.md has the
     census).
     What is kept. The remaining masses keep their positions, so the surface moves only at the
     removed points, to the interpolation of the coarse ones; a patch whose removal would move
     it more than sin(U + l dS) min(hx, hy) / 2^l is kept. Linear momentum is conserved: what
     the removed masses carried (and, under the consistent rule, what re-lumping the masses
     changed; their total stays exactly M) goes to the masses that take the region over (those
     the removed points are now interpolated from, and those whose mass changed) as one common
     velocity change, the change of least kinetic energy. Under the paper's rule mass leaves
     with the particles, so the region speeds up by M_removed / M_remaining of its mean
     velocity (and as its refinement adds the new particles' momentum, every refine-coarsen
     cycle adds momentum; and a removal makes the region 4x lighter per area, so the sheet
     around it springs back: coarsening suits the consistent rule, and the paper's rule keeps
     more thrash and more points, MODEL_NOTES.md); the energy change of every removal is
     measured (ash_stats).
     Never coarsened: a patch whose centre or any removed point is pinned; a patch with any
     point within 2 x thickness of a body (a contact needs its masses: the coarse surface
     between them could pass through an edge) unless desc.coarsen_in_contact is 1, which lets
     it go when every removed point, carried by the coarse lattice, stays at least half a
     thickness outside every body; with feature refinement on, a patch whose centre is within
     the feature distance plus two level-(l-1) cell diagonals of a thin feature (the feature
     test would refine it again at the next sub-step).

     Rules at the border between levels under the paper's rule (the paper leaves them open;
     these are tested; the consistent rule above uses the leaf-cell springs instead):
       - A mass at level l feels the springs to its 8 level-l lattice neighbours and no others.
       - A neighbour that is an active mass (at any level) is used as it is.
       - A lattice point that is not active is a virtual point, interpolated from the level
         below it: an edge midpoint from its 2 end points, a cell centre from its 4 corners,
         recursively until active masses are reached (level 0 is always active). Its velocity is
         interpolated the same way. A virtual point is not a mass: it receives no force.
       - So a coarse mass feels the refined region only through the masses on its own lattice,
         and a fine mass at the edge of a patch pulls on virtual points that move with the coarse
         masses. Forces across a border are therefore one-sided and total momentum is not
         exactly conserved while a sheet is refined (ash_momentum shows the drift; tests report
         it); on a uniform grid every spring acts equally on both ends. Consequence:
         one-sided forces are not the gradient of an energy, and an adaptive sheet keeps some
         motion that drag cannot remove, orders of magnitude more than under the consistent
         rule (tests/test_collide.c prints both; MODEL_NOTES.md has the figures).

     Time stepping. One ash_step advances T = time_step. Level 0 takes `substeps` sub-steps of
     T / substeps; level l takes 2^l times as many. Explicit (forward) Euler, as in the paper:
     a mass due at time t computes its acceleration from the state at t, moves with its old
     velocity until its next due time and only then takes the new velocity. Symplectic Euler:
     the new velocity is taken at once and the mass moves with it.

     Implicit (backward) Euler, desc.integrator = ASH_IMPLICIT_EULER (section >>implicit has
     the details): each step T is `substeps` steps of h = T / substeps (0 means
     1), each taken by every active point at once with each spring's own level constants, since
     backward Euler is stable at any step and the multirate sub-steps exist only for explicit
     stability. One Newton step per step (Baraff and Witkin 1998): (M - h D - h^2 K) dv =
     h (f + h K v), the springs' full stiffness with the transverse part dropped on a compressed
     spring (which keeps the matrix definite), dashpots and drag implicit, the external force
     explicit, clamped points moved to their path's position. The consistent rule's matrix is
     symmetric positive definite (one sparse solve); the paper's rule's one-sided border springs
     make it unsymmetric on a refined sheet, solved by GMRES preconditioned with a symmetric
     network matrix. Solves use CHOLMOD when ASH_USE_CHOLMOD is defined (simplicial LL',
     AMD ordering: single-threaded, no BLAS, bit-reproducible; its symbolic analysis is reused
     until the set of free points changes; stats.solver_analyses / solver_factorizations count
     them; CHOLMOD's own memory comes from SuiteSparse's allocator, not desc.allocator), a
     built-in block-Jacobi conjugate gradient otherwise. After each step the split condition is
     checked on every point; a refinement re-runs the step from its start. A matrix that is not
     positive definite or a solve that does not converge returns ASH_ERR_SOLVER with the sheet
     rolled back. Resting contacts are held inside the solve (a stiff normal constraint and
     Coulomb friction from its impulse), so a sheet rests on a body at one solve per step. check_stability does not apply. Limit: one linearised step is not exactly
     backward Euler; a motion far from linear within one step (a clamp dragging a point over
     several fine spacings per step) can gain a little energy (tests/test_implicit.c measures
     it); more sub-steps remove it.

     Flattened storage (Section 4.1). One grid at the finest level the room allows, as structs
     of arrays with a level byte per node, starting with 2 levels of room and regenerated (every
     value copied bit for bit) when refinement needs more, up to max_level. A binary tree (a
     treap keyed by grid index) holds the active points; per-level lists taken from its in-order
     walk drive the sub-step loop, so a sub-step costs O(active points), not O(grid).

   ONE ash_step, IN ORDER (>>step; each function's section in brackets)
     1. ash__snapshot [>>rollback]: the active points, their state and the bodies' poses, so
        that a failure puts the sheet back exactly.
     2. The integrator's steps. Implicit Euler: ash__implicit_step [>>implicit driver],
        `substeps` coupled steps, each after the wind's pass and followed by clamps,
        collisions and the split test on every point, a refinement re-running it. The
        explicit integrators: sub-steps as long as the finest active level's (tau counts ticks
        of max_level), each by ash__substep:
          0. at a level-0 sub-step, with wind, ash__wind_pass [>>wind]: each mass's share;
          a. ash__advance [>>integrate]: the forces of every mass due at tau (the paper's rule:
             its level's springs [>>forces]; the consistent rule: the leaf springs, every mass
             at every sub-step [>>springs], or under symplectic Euler the springs and bending
             pairs due at tau [>>multirate]; bending [>>bending]) and ash__point_update into
             the other buffer;
          b. ash__advance_clamps: clamped masses onto their paths or bodies;
          c. ash__collide [>>collide]: bodies to the end of the sub-step, then points, thin
             features, and round shapes' axes and box edges against them;
          d. ash__find_creases [>>step]: the split test (ash__creased [>>refine]) on the due
             masses, and feature refinement's candidates;
          e. ash__refine_batch: refines them (within the budget [>>budget]; ash__refine_node, regenerating the grid when it
             needs room [>>refine]; masses re-lumped [>>mass]); then the back-up: a to d again
             for the crease points, their neighbours and the new masses, or for the whole
             sub-step when the finest level changed, under the consistent rule, or with a
             dynamic body, until no split condition holds;
        then the buffers swap and the bodies keep their new poses (ash__bodies_commit).
        with desc.self_collision, at every desc.self_passes-th level-0 sub-step end (implicit:
        after every step) ash__self_pass [>>self]: proximity, continuous collisions and impact
        zones on the sheet's own surface since the last pass.
     3. ash__all_finite: a non-finite or runaway state rolls the step back (ash__rollback).
     4. With desc.coarsen ash__coarsen [>>coarsen]: calm counts, the look-ahead, removals
        (logged, so a failure can still roll the step back) and the momentum they owe; the
        bending pairs of the new set; then ash__clear_undo.
     5. ash__end_stats: the step's statistics (ash_get_stats).

   ERRORS  Every function returns an ash_result; ash_last_error() gives the message of the last
     failure on a sheet. A call that fails leaves the sheet exactly as it was (ash_state_hash is
     unchanged); a step that diverges or runs out of memory is rolled back. ash_create has no
     sheet to hold its message: ash_desc_check(desc, msg, cap) gives it (the field, the rule,
     the unit and the value), and ash_create passes the same text to desc->log. The value
     fields of ash_desc are one table (ash_desc_field_at: type, range, unit, default, doc),
     which the scene files (tools/ash_scene.h) read their keys from; a body's and a shape's
     real members are two more (ash_body_member_at, ash_shape_member_at). Each call that can
     fail clears the message first. A user callback (desc.force, a clamp's or pin's path, a
     body's path) that returns NaN or infinity makes ash_step return NOT_FINITE naming it, the
     step rolled back. Callbacks run inside ash_step and may call the queries that take a
     const sheet (ash_get_view, ash_view_uv, ash_sample, ash_time, ash_get_desc, ash_get_body,
     ash_find_point, ...; during a sub-step they read the state at its start), never a call
     that changes the sheet (ash_step, ash_set_*, ash_pin*, ash_refine_region, ...).

   BODIES  ash_add_body (static, kinematic along a path, or dynamic), ash_set_body_pose (the host
     moves it between steps), ash_remove_body; ash_get_body_contacts and the view's contact
     flags say what touched what in the last step.

   MESHES  ash_get_mesh allocates its arrays; ash_get_mesh_into writes caller buffers (sized
     once by ash_mesh_capacity, or by the counts it returns when short) and allocates nothing;
     ash_mesh_topology says when the index buffer must be uploaded again.

   THREADS  No globals. A sheet may be used from one thread at a time; different sheets are
     independent.

   LICENSE  MIT, see the end of the file.
*/
#ifndef ADAPTIVE_SHEET_H
#define ADAPTIVE_SHEET_H

#include <stddef.h>
#include <stdint.h>

#define ASH_VERSION_MAJOR 0
#define ASH_VERSION_MINOR 1

#ifndef ASH_REAL
#define ASH_REAL double
#endif
/* Storage type of positions and velocities. */
typedef ASH_REAL ash_real;

#ifdef ASH_STATIC
#define ASHDEF static
#else
#define ASHDEF extern
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* Result codes and their messages, in one list so they cannot drift apart. */
#define ASH__RESULTS(X) \
    X(ASH_OK, "ok") \
    X(ASH_ERR_NULL, "a required pointer is NULL") \
    X(ASH_ERR_NOT_FINITE, "a value is NaN or infinite") \
    X(ASH_ERR_RANGE, "a value is out of its allowed range") \
    X(ASH_ERR_SIZE, "a size is too large: the grid would overflow") \
    X(ASH_ERR_NOMEM, "out of memory") \
    X(ASH_ERR_UNSTABLE, "the time step exceeds the explicit integrator's stability bound") \
    X(ASH_ERR_DIVERGED, "the step produced a non-finite or runaway value and was rolled back") \
    X(ASH_ERR_STATE, "the call is not valid in the sheet's current state") \
    X(ASH_ERR_UNAVAILABLE, "the feature was not compiled in") \
    X(ASH_ERR_SOLVER, "the linear solver failed (matrix not positive definite)") \
    X(ASH_ERR_PARSE, "malformed input")

typedef enum ash_result {
#define ASH__ENUM(name, msg) name,
    ASH__RESULTS(ASH__ENUM)
#undef ASH__ENUM
    ASH_RESULT_COUNT
} ash_result;

typedef enum ash_rule {
    ASH_RULE_PAPER = 0,     /* same particle mass at every level, stiffness doubled per level */
    ASH_RULE_CONSISTENT = 1, /* mass per area and stretch stiffness kept at every level */
    ASH_RULE_COUNT
} ash_rule;

typedef enum ash_integrator {
    ASH_EXPLICIT_EULER = 0,   /* forward Euler, the paper's */
    ASH_SYMPLECTIC_EULER = 1, /* semi-implicit Euler: velocity first, then position */
    ASH_IMPLICIT_EULER = 2,   /* backward Euler, one Newton step: CHOLMOD (ASH_USE_CHOLMOD) or the
                                 built-in conjugate gradient; see THE MODEL, Time stepping */
    ASH_INTEGRATOR_COUNT
} ash_integrator;

/* Allocator hooks. free receives the size that was allocated. */
typedef struct ash_allocator {
    void *(*alloc)(void *user, size_t size);
    void (*free)(void *user, void *ptr, size_t size);
    void *user;
} ash_allocator;

/* Log levels passed to the logger. */
enum { ASH_LOG_ERROR = 0, ASH_LOG_WARN = 1, ASH_LOG_INFO = 2 };
typedef void (*ash_log_fn)(void *user, int level, const char *message);

/* What the external force hook knows about the point it is called for. */
typedef struct ash_force_point {
    double u, v;       /* material coordinates in [0, 1] */
    double mass;       /* kg */
    double area;       /* m^2: the share of the sheet the point stands for (ash_view.area); the
                          areas of all points add up to size_x size_y under either rule */
    double normal[3];  /* unit normal of the surface at the point, from its level's lattice
                          neighbours (+axis_u x axis_v on the flat sheet); 0 if degenerate */
    double pos[3], vel[3];
    double t;          /* s */
    int index;         /* the point's k in ash_get_view */
    int level;
} ash_force_point;

/* External force on a point (newtons) into force_out (zeroed before the call), called for
   each mass on each of its sub-steps: pressure is p->area times a pressure along p->normal. */
typedef void (*ash_force_fn)(void *user, const ash_force_point *p, double force_out[3]);

/* Wind velocity (m/s) at time t and position pos, for gusts: replaces desc.wind when set. */
typedef void (*ash_wind_fn)(void *user, double t, const double pos[3], double wind_out[3]);

/* Prescribed path of a clamped point: its position at time t (seconds since create). */
typedef void (*ash_path_fn)(void *user, double t, double pos_out[3]);

/* Everything a sheet is made from. Get one from ash_desc_default() and change what you need:
   every field is used as given (a zero is a zero, not "the default"). */
typedef struct ash_desc {
    int nx, ny;                 /* level-0 masses across u and v, each >= 2         (10, 10) */
    double size_x, size_y;      /* side lengths, m                                 (1, 1)   */
    double origin[3];           /* position of material point (0,0), m             (0,0,0)  */
    double axis_u[3], axis_v[3];/* unit directions of u and v in space        ((1,0,0),(0,1,0)) */
    double mass;                /* total mass of the level-0 sheet, kg             (0.1)    */
    double stiffness;           /* level-0 spring constant k, N/m                  (100)    */
    double damping;             /* level-0 dashpot c along each spring, N s/m      (0.2)    */
    double bending;             /* bending rigidity per unit width B, N m; 0: none, the
                                   paper's membrane (THE MODEL, Bending)      (9.807e-6)    */
    double gravity[3];          /* m/s^2                                        (0,0,-9.81) */
    double drag;                /* air drag per unit mass, force -drag m v, 1/s    (0)      */
    double air_density;         /* rho, for wind_drag and wind_lift, kg/m^3        (1.2)    */
    double wind[3];             /* wind velocity, m/s; wind_fn replaces it     (0, 0, 0)    */
    double wind_drag;           /* C_d of the surface's triangles (THE MODEL, Wind); 0 and
                                   wind_lift 0: no aerodynamics                     (0)      */
    double wind_lift;           /* C_l of the surface's triangles                   (0)      */
    double time_step;           /* T, s                                            (1/60)   */
    int substeps;               /* level-0 sub-steps per step; 0: the smallest count that
                                   satisfies the stability bound                   (0)      */
    double split_angle;         /* S, degrees                                      (25)     */
    double split_angle_step;    /* dS, degrees added per level                     (15)     */
    int max_level;              /* deepest level, 0..ASH_MAX_LEVEL                  (3)      */
    int initial_room;           /* levels of room in the first grid                (2)      */
    int start_level;            /* refine the whole sheet to this level at create   (0)      */
    int adaptive;               /* 1: the split condition refines; 0: only explicit calls (1) */
    int coarsen;                /* 1: remove refined patches that stay flat (THE MODEL,
                                   Coarsening);
                                   0 is the paper's behaviour, bit for bit          (1)      */
    double unsplit_angle;       /* U, degrees: a level-l patch is flat while every opposite-
                                   spring angle in it is below U + l dS; with coarsen on,
                                   0 <= U < split_angle (so U + l dS < S + l dS)     (10)     */
    int coarsen_steps;          /* with coarsen on: consecutive flat steps before a patch is
                                   removed, 1..65535 (the hysteresis window)          (30)     */
    int coarsen_lookahead;      /* with coarsen on: a patch goes only if, carried on at its
                                   velocities for this many steps, it would still be below
                                   the split tolerance; 0..65535, 0: no look-ahead    (10)     */
    int coarsen_in_contact;     /* with coarsen on: 1 lets a patch near a body go when the
                                   coarse surface stays outside every body and no body
                                   edge or corner lies under the patch; 0 keeps every
                                   patch within 2 thickness of one                  (1)      */
    ash_rule rule;              /*                                            (CONSISTENT)  */
    ash_integrator integrator;  /*                                         (SYMPLECTIC_EULER) */
    int check_stability;        /* 1: refuse a step above the explicit bound       (1)      */
    double thickness;           /* collision radius of a point, m                  (0.005)  */
    int self_collision;         /* 1: the sheet's layers keep thickness apart and never pass
                                   through each other (THE MODEL, Self-collision)  (0)      */
    double self_friction;       /* Coulomb coefficient between layers           (0.3)      */
    int self_passes;            /* self-collision passes per step, at level-0 sub-step ends
                                   spread evenly; 0: after every level-0 sub-step  (2)      */
    int max_points;             /* budget: refinement waits past this many active points
                                   (ash_stats.deferred); 0: no cap                  (0)      */
    double step_budget;         /* budget: refinement waits once a step has run this long
                                   (desc.clock, s; not reproducible); 0: none       (0)      */
    ash_force_fn force;         /* optional external force                          (NULL)   */
    void *force_user;
    ash_wind_fn wind_fn;        /* optional wind field (gusts), replacing desc.wind (NULL)   */
    void *wind_user;
    ash_allocator allocator;    /* alloc NULL: ASH_MALLOC / ASH_FREE                        */
    ash_log_fn log;             /* NULL: silent */
    void *log_user;
    double (*clock)(void *user);/* seconds, for the statistics; NULL: clock() */
    void *clock_user;
} ash_desc;

#define ASH_MAX_LEVEL 10

/* The value fields of ash_desc as data: one table inside the library describes each (its
   type, range, unit, default, a line of documentation and its scene-file key) and makes
   ash_desc_default, ash_desc_check, the scene files' [sheet], [solver] and [adaptivity] keys
   (tools/ash_scene.h) and their reference (ash_run --keys). The hooks (force, wind_fn,
   allocator, log, clock and their user pointers) are not in it. */
typedef enum ash_field_type {
    ASH_FIELD_INT,  /* int */
    ASH_FIELD_BOOL, /* int: 0 off, anything else on */
    ASH_FIELD_ENUM, /* an int-sized enum: 0 .. its count - 1, named by names[] */
    ASH_FIELD_REAL, /* double */
    ASH_FIELD_VEC3  /* double[3]: the range applies to each component */
} ash_field_type;

/* ash_desc_field.flags */
enum {
    ASH_FIELD_LO_OPEN = 1,    /* lo itself is out of range: the value must be > lo */
    ASH_FIELD_UNIT = 2,       /* VEC3: a unit vector (its length within 1e-6 of 1) */
    ASH_FIELD_IF_COARSEN = 4, /* checked, and used, only with coarsen on */
    ASH_FIELD_SIZE = 8        /* above hi is ASH_ERR_SIZE (the grid would not fit), not RANGE */
};

typedef struct ash_desc_field {
    const char *name;          /* the member: desc.name */
    ash_field_type type;
    size_t offset;             /* offsetof(ash_desc, name) */
    int flags;                 /* ASH_FIELD_* */
    double lo, hi;             /* what ash_desc_check accepts; +-HUGE_VAL: no bound */
    double file_lo, file_hi;   /* what scene files accept: inside lo..hi, finite and sane */
    const char *unit;          /* SI ("N/m", "deg" for angles), "" for a pure number */
    double def[3];             /* the value ash_desc_default gives (VEC3: all three) */
    const char *const *names;  /* ENUM: the value names, NULL-terminated; else NULL */
    const char *section, *key; /* scene files: [section] key = value; key NULL: no key */
    const char *doc;           /* one line */
} ash_desc_field;

/* The number of table entries, and entry i (NULL outside 0 .. count - 1). */
ASHDEF int ash_desc_field_count(void);
ASHDEF const ash_desc_field *ash_desc_field_at(int i);

/* The entry of member name ("stiffness"), NULL if there is none. */
ASHDEF const ash_desc_field *ash_desc_field_named(const char *name);

/* Reads field f of desc into v (one number, three for VEC3; INT, BOOL and ENUM as exact
   doubles), or writes it from v, unchecked: ash_desc_check says whether the result is valid.
   An INT, BOOL or ENUM is written as v[0] converted to int. */
ASHDEF void ash_desc_get(const ash_desc *desc, const ash_desc_field *f, double v[3]);
ASHDEF void ash_desc_set(ash_desc *desc, const ash_desc_field *f, const double v[3]);

/* Statistics of the last step and totals since create: the rows of the paper's Table 1. */
typedef struct ash_phase_times {
    double collision, dynamics, backup, refinement, total; /* seconds */
    double coarsening; /* seconds: the end-of-step flatness test and removals (desc.coarsen) */
    double self_collision; /* seconds: the part of collision spent on the sheet's own layers */
} ash_phase_times;

typedef struct ash_stats {
    ash_phase_times step, sum;      /* last step; since create */
    int64_t steps;
    int active_points;              /* after the last step */
    int finest_level;
    int room;                       /* levels of room in the grid */
    int grid_nodes;                 /* nodes in the flattened grid (core, without padding) */
    int64_t spring_evals, substeps, refinements, backups, regenerations;     /* last step */
    int64_t spring_evals_sum, substeps_sum, refinements_sum, backups_sum;    /* totals */
    int64_t collision_tests, contacts;                                       /* last step */
    int64_t solver_analyses, solver_factorizations;                          /* totals */
    /* Coarsening (desc.coarsen), last step and totals: patches removed; thrash cycles (a patch
       refined again fewer than coarsen_steps steps after it was removed: a refine, coarsen,
       refine cycle inside the hysteresis window); the change of total energy (kinetic +
       gravitational + elastic, J) that the removals made; the largest distance the surface
       moved at a removed point (m; bounded by sin(U + l dS) min(hx, hy) / 2^l). */
    int64_t coarsenings, coarsenings_sum, thrash_cycles, thrash_cycles_sum;
    double coarsen_energy, coarsen_energy_sum, coarsen_move, coarsen_move_max;
    /* Budget (desc.max_points, desc.step_budget): split candidates it turned away (a candidate
       that stays creased is counted again at each sub-step it waits), last step and totals;
       budget_bound is 1 if it turned any away in the last step, and that step's coarsening
       then removed calm patches after one calm step instead of coarsen_steps. */
    int64_t deferred, deferred_sum;
    int budget_bound;
    /* Self-collision (desc.self_collision), last step: pairs pushed apart to the thickness,
       pairs stopped from passing through, impact zones moved as one, and intervals whose zones
       would not separate (every free mass was put back where the interval began). */
    int64_t self_contacts, self_impacts, self_zones, self_freezes;
} ash_stats;

/* Zero-copy read-only view of the active points. index[k] is the grid index of the k-th active
   point (in increasing grid order); x[index[k]] etc. are its state. Invalidated by anything
   that refines or steps the sheet. */
typedef struct ash_view {
    int count;
    const int32_t *index;
    const ash_real *x, *y, *z, *vx, *vy, *vz;
    const uint8_t *level;
    int stride, pad, room; /* grid index = (j + pad) * stride + (i + pad), i, j at full room */
    int core_w, core_h;    /* nodes across the grid */
    const ash_real *mass;  /* mass[index[k]]: the point's mass, kg */
    const ash_real *area;  /* area[index[k]]: the share of the sheet it stands for, m^2 */
    const uint8_t *contact; /* contact[index[k]]: 1 if the point touched a body in the last step */
} ash_view;

/* A crack-free triangle mesh of the adaptive surface, in plain arrays an engine can upload. */
typedef struct ash_mesh {
    int vertex_count, triangle_count;
    float *positions;   /* 3 per vertex */
    float *normals;     /* 3 per vertex, unit, area-weighted over adjacent triangles */
    float *uvs;         /* 2 per vertex, material coordinates */
    uint8_t *levels;    /* level of each vertex: a mass's level, or its leaf cell's if virtual */
    uint32_t *indices;  /* 3 per triangle, counter-clockwise seen from +axis_u x axis_v */
} ash_mesh;

/* An active spring in material coordinates, for drawing a refinement map. */
typedef struct ash_spring {
    float u0, v0, u1, v1;
    uint8_t level;
} ash_spring;

/* ---- lifecycle ---- */

typedef struct ash_sheet ash_sheet;

/* The recommended cloth: a 10 x 10 sheet of 1 m x 1 m and 100 g/m^2 that may refine to 73 x 73
   (S = 25, dS = 15, 3 levels), the consistent rule (mass and stiffness per area kept at every
   level), bending of a light cotton (0.1 gf cm^2/cm: folds of its 2.2 cm bending length, so
   refinement converges), symplectic Euler with each level at its own rate, and coarsening
   (in contact too); gravity along -z. Every field is at its table default (ash_desc_field). */
ASHDEF ash_desc ash_desc_default(void);

/* The paper's model, one switch away: ash_desc_default() with the paper's refinement rule
   (equal particle masses, stiffness doubled per level), forward Euler, no bending and no
   coarsening, as Hutchinson, Preston and Hewitt simulate it (examples/fig*.ini say the same). */
ASHDEF ash_desc ash_desc_paper(void);

/* Checks desc exactly as ash_create does and returns the result; msg (cap bytes, may be NULL)
   receives the reason, which begins with the field it is about and names the rule, the unit
   and the value: "desc.stiffness must be > 0 N/m (got -100)". ash_create has no sheet to keep
   its message in (ash_last_error needs one): it passes the same text to desc->log, and this
   is how any other caller reads it. Errors: NULL (allocator half set), NOT_FINITE, RANGE,
   SIZE (nx, ny, or the grid at max_level too large), UNSTABLE (an explicit integrator with
   check_stability on and time_step / substeps above the bound, or no stable sub-step). */
ASHDEF ash_result ash_desc_check(const ash_desc *desc, char *msg, size_t cap);

/* Validates desc (ash_desc_check) and creates a sheet lying flat from origin along axis_u and
   axis_v. On failure *out is NULL and nothing is allocated; errors: those of ash_desc_check,
   and NULL (desc or out), NOMEM. */
ASHDEF ash_result ash_create(const ash_desc *desc, ash_sheet **out);

/* Frees the sheet and everything it owns. NULL is ignored. */
ASHDEF void ash_destroy(ash_sheet *sheet);

/* The message of the last failed call on this sheet, naming the call and the field or callback
   ("ash_add_body: desc.friction_kinetic must be <= ..."). Every call that returns an ash_result
   clears it when it starts, so after a success it is "". */
ASHDEF const char *ash_last_error(const ash_sheet *sheet);

/* The fixed message of a result code. */
ASHDEF const char *ash_result_string(ash_result r);

/* ---- simulation ---- */

/* Advances one step T (desc.time_step), refining where the split condition holds. On DIVERGED
   or NOMEM the sheet is rolled back to its state before the call. */
ASHDEF ash_result ash_step(ash_sheet *sheet);

/* Clamps level-0 mass (i, j), 0 <= i < nx, 0 <= j < ny. With path NULL it stays where it is;
   otherwise it follows path(user, t) and moves with the path's velocity. Clamping again
   replaces the path. Errors: NULL (sheet), RANGE. */
ASHDEF ash_result ash_clamp(ash_sheet *sheet, int i, int j, ash_path_fn path, void *user);

/* Releases a clamp made by ash_clamp (RANGE if (i, j) is not clamped). */
ASHDEF ash_result ash_unclamp(ash_sheet *sheet, int i, int j);

/* Pins the k-th active point of ash_get_view, at any level, as ash_clamp pins a level-0 mass:
   held where it is (path NULL) or moved along path(user, t). Coarsening never removes a pinned
   point. Errors: NULL (sheet), RANGE (k not active), NOMEM. */
ASHDEF ash_result ash_pin(ash_sheet *sheet, int k, ash_path_fn path, void *user);

/* Releases the pin of the k-th active point, whatever holds it (RANGE if it is not pinned). */
ASHDEF ash_result ash_unpin(ash_sheet *sheet, int k);

/* Pins the k-th active point to body id (an attachment: a cape on a character, a flag on its
   pole): it moves with the body as if glued at offset (m, in the body's frame; NULL: where the
   point is now), taking the body's pose at the end of every sub-step and the velocity that
   gets it there. One way: the sheet does not pull the body. Pinning again replaces what held
   the point; ash_unpin releases it; ash_remove_body releases the body's pins. Errors: NULL
   (sheet), RANGE (k, id), NOT_FINITE (offset), NOMEM. */
ASHDEF ash_result ash_pin_to_body(ash_sheet *sheet, int k, int id, const double offset[3]);

/* *k receives the active point nearest to material (u, v) (distances in metres on the flat
   sheet; ties to the lower k), for ash_pin, ash_pin_to_body or ash_set_point by (u, v):
   refine first (ash_refine_region) where a pin must sit closer than the coarse spacing.
   Errors: NULL (sheet or k), RANGE ((u, v) outside [0, 1] x [0, 1]; *k = -1). */
ASHDEF ash_result ash_find_point(const ash_sheet *sheet, double u, double v, int *k);

/* Refines every mass in the material rectangle [u0,u1] x [v0,v1] (each in [0,1], u0 <= u1,
   v0 <= v1) until every mass there is at `level` (<= max_level); the 8 new masses of each
   refinement may reach just outside. This is how Figure 5's bands are made. */
ASHDEF ash_result ash_refine_region(ash_sheet *sheet, double u0, double v0, double u1, double v1,
                                    int level);

/* Sets position and/or velocity (either may be NULL) of the k-th active point of ash_get_view.
   For tests and for starting a sheet stretched or moving. Errors: RANGE, NOT_FINITE. */
ASHDEF ash_result ash_set_point(ash_sheet *sheet, int k, const double pos[3], const double vel[3]);

/* ---- queries ---- */
/* On a NULL sheet every query returns zero (an empty view, zeroed stats and desc, zero time,
   mass, angle, penetration and hash) and writes zeros to its outputs: never a crash. */

/* Zero-copy view of the active points (see ash_view). */
ASHDEF ash_view ash_get_view(const ash_sheet *sheet);

/* Material coordinates (u, v) of the k-th point of a view; (0, 0) for a NULL view or a k
   outside 0..count-1. */
ASHDEF void ash_view_uv(const ash_view *view, int k, double *u, double *v);

/* Statistics of the last step and totals (Table 1 rows and counts). */
ASHDEF ash_stats ash_get_stats(const ash_sheet *sheet);

/* Simulated time since create, s. */
ASHDEF double ash_time(const ash_sheet *sheet);

/* The desc the sheet was made with, with substeps resolved. */
ASHDEF ash_desc ash_get_desc(const ash_sheet *sheet);

/* Position (and velocity, may be NULL) of the adaptive surface at material (u, v): bilinear on
   the leaf cell that holds it, whose corners are masses or virtual points. RANGE outside [0,1]. */
ASHDEF ash_result ash_sample(const ash_sheet *sheet, double u, double v, double pos[3],
                             double vel[3]);

/* Total mass of the active masses (kg), linear momentum (kg m/s) and energies (J): kinetic,
   gravitational (relative to z = 0 along gravity) and elastic (each spring felt by a mass
   counts half for that mass, so a spring between two masses counts once). */
ASHDEF double ash_total_mass(const ash_sheet *sheet);
ASHDEF void ash_momentum(const ash_sheet *sheet, double p[3]);
ASHDEF void ash_energy(const ash_sheet *sheet, double *kinetic, double *gravity, double *elastic);

/* The bending part of the elastic energy (THE MODEL, Bending), J: 0 without bending. */
ASHDEF double ash_bending_energy(const ash_sheet *sheet);

/* Largest crease (opposite-spring deviation) angle at any active mass, degrees. */
ASHDEF double ash_max_crease_angle(const ash_sheet *sheet);

/* The crease angle of the k-th active point of ash_get_view, degrees, as the split test sees
   it; *tolerance (may be NULL) receives its level's split angle S + l dS. 0 (and 0) outside
   0 .. count - 1. Where a sheet refines, and why, point by point. */
ASHDEF double ash_point_crease_angle(const ash_sheet *sheet, int k, double *tolerance);

/* 64-bit FNV-1a hash of everything that defines the sheet's state (active points, levels, state
   bits, clamps, time); it does not depend on the grid's room. Two equal hashes mean equal
   states for all practical purposes. */
ASHDEF uint64_t ash_state_hash(const ash_sheet *sheet);

/* ---- output ---- */

/* Builds the crack-free mesh of the current surface. Leaf cells of the quadtree become two
   triangles, or a fan around their centre when a finer neighbour adds points on their edges, so
   no vertex lies on another triangle's edge. Free with ash_mesh_free. Allocates the five
   arrays through the sheet's allocator; ash_get_mesh_into allocates nothing. */
ASHDEF ash_result ash_get_mesh(const ash_sheet *sheet, ash_mesh *out);
ASHDEF void ash_mesh_free(const ash_sheet *sheet, ash_mesh *mesh);

/* Caller-owned buffers for ash_get_mesh_into: the same mesh as ash_get_mesh, written where the
   caller says. positions and indices are required, normals, uvs and levels optional (NULL).
   stride: floats from one vertex to the next in positions, normals and uvs, so they may be
   three offsets into one interleaved array (e.g. stride 8: position, normal, uv); 0 packs each
   array (3, 3 and 2 floats). */
typedef struct ash_mesh_buffers {
    float *positions, *normals, *uvs;
    uint8_t *levels;
    uint32_t *indices;        /* 3 per triangle */
    int vertex_capacity;      /* vertices the arrays hold */
    int triangle_capacity;    /* triangles indices holds */
    int stride;               /* 0, or >= 3 floats */
    int vertex_count, triangle_count; /* out: the mesh's counts, set also when short */
} ash_mesh_buffers;

/* Fills caller buffers with the current mesh and allocates nothing (scratch lives in the
   sheet: do not call it on one sheet from two threads at once). When a capacity is short it
   returns RANGE with vertex_count and triangle_count set to what is needed and writes nothing
   else; ash_mesh_capacity bounds them for every refinement a desc allows. */
ASHDEF ash_result ash_get_mesh_into(const ash_sheet *sheet, ash_mesh_buffers *buffers);

/* The largest vertex and triangle counts any mesh of a sheet made from desc can have (the
   sheet uniform at desc->max_level: a fan leaf never has more than the cells it spans would).
   RANGE if desc is not valid or the counts do not fit an int. */
ASHDEF ash_result ash_mesh_capacity(const ash_desc *desc, int *max_vertices, int *max_triangles);

/* A number that changes when, and only when, the mesh's vertex set and triangles change
   (refinement, coarsening): while it holds, vertex and triangle counts, indices, uvs and
   levels are those of the last mesh, and only positions and normals move. 0 for NULL. */
ASHDEF uint64_t ash_mesh_topology(const ash_sheet *sheet);

/* The refinement map: the level of each cell of the parameter domain at the grid's full room,
   w = (nx-1) 2^room by h = (ny-1) 2^room, row-major with v rows. With out NULL only w and h
   are returned. RANGE if cap < w * h. */
ASHDEF ash_result ash_get_cell_levels(const ash_sheet *sheet, uint8_t *out, size_t cap, int *w,
                                      int *h);

/* The springs the active masses feel, in material coordinates, for drawing. Returns the count;
   writes at most cap (out may be NULL to count). */
ASHDEF size_t ash_get_springs(const ash_sheet *sheet, ash_spring *out, size_t cap);

/* The explicit stability bound for the sheet's desc: the largest level-0 sub-step dt for which
   every level satisfies the (sufficient, Gershgorin) Euler bound, s. 0 if none exists (explicit
   Euler with no damping). */
ASHDEF double ash_stable_substep(const ash_desc *desc);

/* ---- collisions (Section 5) ---- */

/* Convex pieces. Each has its own frame inside its body: center, and rotation (row-major
   3x3, shape axes in body coordinates; all zero means identity). Capsules and cylinders run
   along the shape's z axis; a plane's normal is its z axis (the solid side is -z). */
typedef enum ash_shape_type {
    ASH_SHAPE_SPHERE = 0, ASH_SHAPE_BOX, ASH_SHAPE_CAPSULE, ASH_SHAPE_CYLINDER, ASH_SHAPE_PLANE,
    ASH_SHAPE_HULL, /* convex hull of points, collided through libccd (ASH_USE_CCD) */
    ASH_SHAPE_COUNT
} ash_shape_type;

typedef struct ash_shape {
    ash_shape_type type;
    double center[3];        /* m, in the body frame */
    double rotation[9];
    double radius;           /* sphere, capsule, cylinder, m */
    double half_extents[3];  /* box, m */
    double half_height;      /* capsule and cylinder: half the length of the axis, m */
    const double *points;    /* hull: point_count x 3, shape frame; copied by ash_add_body */
    int point_count;
    const uint32_t *faces;   /* hull, optional: face_count triangles (3 indices) for drawing */
    int face_count;
} ash_shape;

/* Pose of a kinematic body at time t: position (m) and orientation quaternion (w, x, y, z). */
typedef void (*ash_body_path_fn)(void *user, double t, double pos[3], double quat[4]);

/* A body: a compound of convex shapes. Static (no path, not dynamic), kinematic (path), or a
   dynamic rigid body that the sheet pushes back (two-way coupling, Section 5). */
typedef struct ash_body_desc {
    const ash_shape *shapes;
    int shape_count;
    double position[3];       /* m */
    double orientation[4];    /* unit quaternion w, x, y, z; all zero means identity */
    double velocity[3];       /* dynamic bodies: initial, m/s */
    double angular_velocity[3]; /* dynamic bodies: initial, world frame, rad/s */
    int dynamic;              /* 1: rigid body with mass and inertia */
    double mass;              /* dynamic: kg */
    double inertia[3];        /* dynamic: principal moments in the body frame, kg m^2 */
    int use_gravity;          /* dynamic: 1 to fall with the sheet's gravity */
    ash_body_path_fn path;    /* kinematic: pose over time (NULL: static or dynamic) */
    void *path_user;
    double friction_static;   /* Coulomb coefficient: a contact sticks while |vt| <= mu_s dvn */
    double friction_kinetic;  /* Coulomb coefficient while sliding */
    double restitution;       /* 0 (inelastic) .. 1: fraction of normal approach speed returned */
} ash_body_desc;

/* A static body with no shapes, friction 0.5 / 0.4, restitution 0. */
ASHDEF ash_body_desc ash_body_desc_default(void);

/* The real-valued members of ash_body_desc and of ash_shape, one row each, as ash_add_body
   checks them: every component finite and inside [lo, hi] (+-HUGE_VAL: no bound). The rules
   across members come after them: a unit (or all-zero) quaternion, friction_kinetic <=
   friction_static, a dynamic body's mass > 0 and no path, shapes non-NULL when counted. */
typedef struct ash_member {
    const char *name; /* desc.name, or desc.shapes[k].name */
    size_t offset;    /* offsetof in its struct */
    int count;        /* components: 1, 3, 4 or 9 */
    double lo, hi;
    const char *unit; /* SI, "" for a pure number */
} ash_member;

/* Row i of the body desc's and the shape's tables; NULL outside 0 .. count - 1. */
ASHDEF const ash_member *ash_body_member_at(int i);
ASHDEF const ash_member *ash_shape_member_at(int i);

/* Adds a body; *id (may be NULL) receives its index. Shapes and hull points are copied.
   Errors: NULL, NOT_FINITE, RANGE (bad sizes, non-unit quaternion, negative mass or inertia,
   friction or restitution out of range), UNAVAILABLE (a hull without ASH_USE_CCD), NOMEM; the
   message (ash_last_error) names the member: "ash_add_body: desc.shapes[1].radius must be >= 0
   m (got -0.1)". */
ASHDEF ash_result ash_add_body(ash_sheet *sheet, const ash_body_desc *desc, int *id);

/* Number of bodies. */
ASHDEF int ash_body_count(const ash_sheet *sheet);

/* Sets body id's pose and velocities from the host (an engine's character, a tool's gizmo):
   from the next step on it moves from this pose at these velocities (m/s, rad/s in the world
   frame), which the sheet's contacts and friction see, until the next call. For a static body
   this makes it host-driven; a dynamic body is teleported and keeps integrating; a body with a
   path keeps its path (RANGE). quat is a unit quaternion (w, x, y, z) or all zero (identity);
   vel and angvel may be NULL (zero). Errors: NULL, RANGE, NOT_FINITE (naming the argument). */
ASHDEF ash_result ash_set_body_pose(ash_sheet *sheet, int id, const double pos[3], const double quat[4],
                                    const double vel[3], const double angvel[3]);

/* Removes body id; bodies after it move down one id, and points pinned to it are released
   (ash_pin_to_body). Errors: NULL, RANGE. */
ASHDEF ash_result ash_remove_body(ash_sheet *sheet, int id);

/* Body id's contacts in the last successful step: how many point and feature contacts it had
   (a sub-step re-run after a refinement counts its contacts again) and the total impulse it
   gave the sheet, N s (the sheet gave it the opposite). Either output may be NULL. The view's
   contact array says which points touched a body. Errors: NULL, RANGE. */
ASHDEF ash_result ash_get_body_contacts(const ash_sheet *sheet, int id, int *count, double impulse[3]);

/* Current pose and velocities of body id (any argument but sheet may be NULL). */
ASHDEF ash_result ash_get_body(const ash_sheet *sheet, int id, double pos[3], double quat[4],
                               double vel[3], double angvel[3]);

/* World-space triangles of body id's shapes (boxes, hulls as their support polygons, round
   shapes tessellated with `segments` around), for drawing: returns the triangle count, writes
   at most cap triangles (9 floats each) into tris (may be NULL to count). */
ASHDEF int ash_body_triangles(const ash_sheet *sheet, int id, int segments, float *tris, int cap);

/* Deepest penetration of any active point (a sphere of desc.thickness) into any body, m (0 if
   none). Tests use it to check that nothing is inside an obstacle. */
ASHDEF double ash_max_penetration(const ash_sheet *sheet);

/* Options for contact-driven refinement: refine leaf cells within `distance` (m) of a thin
   feature of an obstacle (pole tips, box and hull vertices and edges, cylinder rims), beside
   the paper's crease test, so that coarse regions meet thin features with fine masses.
   0 turns it off (the default). */
ASHDEF ash_result ash_set_feature_refinement(ash_sheet *sheet, double distance);

#ifdef __cplusplus
}
#endif
#endif /* ADAPTIVE_SHEET_H */

/* ======================================================================================== */
#ifdef ADAPTIVE_SHEET_IMPLEMENTATION
#ifndef ASH__IMPLEMENTED
#define ASH__IMPLEMENTED

#include <math.h>
#include <string.h>
#include <stdio.h>
#include <stdarg.h>
#include <time.h>

#if defined(ASH_MALLOC) != defined(ASH_FREE)
#error "define both ASH_MALLOC and ASH_FREE, or neither"
#endif
#ifndef ASH_MALLOC
#include <stdlib.h>
#define ASH_MALLOC(size) malloc(size)
#define ASH_FREE(ptr) free(ptr)
#endif
#ifndef ASH_ASSERT
#include <assert.h>
#define ASH_ASSERT(x) assert(x)
#endif
#ifndef ASH_ACCUM
#define ASH_ACCUM 0
#endif

/* >>util ------------------------------------------------------------------------------- */

/* Force accumulation. Forces on a node are gathered into a local accumulator (DEPENDENCIES:
   a long double local is cheap, long double arrays are not); the paper stored every attribute
   in increased precision because the refined sheet sums more terms. */
#if ASH_ACCUM == 0
typedef long double ash__acc;
#define ASH__ACC_ZERO(a) ((a) = 0.0L)
#define ASH__ACC_ADD(a, x) ((a) += (long double)(x))
#define ASH__ACC_GET(a) ((double)(a))
#elif ASH_ACCUM == 1
typedef double ash__acc;
#define ASH__ACC_ZERO(a) ((a) = 0.0)
#define ASH__ACC_ADD(a, x) ((a) += (double)(x))
#define ASH__ACC_GET(a) (a)
#elif ASH_ACCUM == 2
typedef float ash__acc;
#define ASH__ACC_ZERO(a) ((a) = 0.0f)
#define ASH__ACC_ADD(a, x) ((a) += (float)(x))
#define ASH__ACC_GET(a) ((double)(a))
#elif ASH_ACCUM == 3
typedef struct { double s, c; } ash__acc;
#define ASH__ACC_ZERO(a) ((a).s = 0.0, (a).c = 0.0)
#define ASH__ACC_ADD(a, x) ash__neumaier(&(a), (double)(x))
#define ASH__ACC_GET(a) ((a).s + (a).c)
static void ash__neumaier(ash__acc *a, double x)
{
    double t = a->s + x;
    if (fabs(a->s) >= fabs(x)) a->c += (a->s - t) + x;
    else a->c += (x - t) + a->s;
    a->s = t;
}
#else
#error "ASH_ACCUM must be 0 (long double), 1 (double), 2 (float) or 3 (compensated double)"
#endif

#define ASH__INACTIVE 0xFFu
#define ASH__OUTSIDE 0xFEu
#define ASH__FLAG_CLAMPED 1u
#define ASH__FLAG_LOGGED 2u /* its level at the start of the call is in the undo log */
#define ASH__FLAG_LAYERED 4u /* within 2 thickness of another layer of the sheet this step (>>self) */
#define ASH__PI 3.14159265358979323846

enum { ASH__DIRS = 8 };
/* Lattice directions; opposite pairs are (0,1) (2,3) (4,5) (6,7). */
static const int ash__dx[ASH__DIRS] = {1, -1, 0, 0, 1, -1, 1, -1};
static const int ash__dy[ASH__DIRS] = {0, 0, 1, -1, 1, -1, -1, 1};

static int ash__finite(double x) { return x == x && x - x == 0.0; }
static int ash__finite3(const double *v)
{
    return ash__finite(v[0]) && ash__finite(v[1]) && ash__finite(v[2]);
}
/* 3-vectors and row-major 3x3 matrices. */
static void ash__mat_vec(const double R[9], const double v[3], double o[3])
{
    o[0] = R[0] * v[0] + R[1] * v[1] + R[2] * v[2];
    o[1] = R[3] * v[0] + R[4] * v[1] + R[5] * v[2];
    o[2] = R[6] * v[0] + R[7] * v[1] + R[8] * v[2];
}
static void ash__mat_tvec(const double R[9], const double v[3], double o[3])
{
    o[0] = R[0] * v[0] + R[3] * v[1] + R[6] * v[2];
    o[1] = R[1] * v[0] + R[4] * v[1] + R[7] * v[2];
    o[2] = R[2] * v[0] + R[5] * v[1] + R[8] * v[2];
}
static void ash__mat_mul(const double A[9], const double B[9], double C[9])
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}
static void ash__cross(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
static double ash__dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static double ash__norm(const double a[3]) { return sqrt(ash__dot(a, a)); }

static int ash__ctz(int x, int cap)
{
    int n = 0;
    if (x == 0) return cap;
    while (!(x & 1) && n < cap) { x >>= 1; n++; }
    return n;
}

/* The state a buffer holds per node, one row each: X(name, pending). pending rows are the
   velocity change an explicit Euler mass takes at the end of its current period; they are
   allocated only for an integrator that keeps pending velocities (ash__integrators), and are
   NULL otherwise. */
#define ASH__BUF_ARRAYS(X) \
    X(x, 0) X(y, 0) X(z, 0) X(vx, 0) X(vy, 0) X(vz, 0) X(px, 1) X(py, 1) X(pz, 1)

/* One buffer of state: positions, velocities and the pending velocity changes. */
typedef struct ash__buf {
#define ASH__BUF_FIELD(name, pending) ash_real *name;
    ASH__BUF_ARRAYS(ASH__BUF_FIELD)
#undef ASH__BUF_FIELD
} ash__buf;

/* A pinned point: its lattice coordinates at ASH_MAX_LEVEL (independent of the grid's room),
   and what holds it: body >= 0 (at offset in its frame), else path, else anchor. */
typedef struct ash__clamp {
    int32_t fi, fj;
    ash_path_fn path;
    void *user;
    double anchor[3];
    int body;
    double offset[3];
} ash__clamp;

typedef struct ash__undo {
    int32_t i, j;
    uint8_t room, old_level;
} ash__undo;

/* A spring of the consistent rule: grid indices of its ends (masses or virtual points). */
typedef struct ash__spring { double rest, damping; int32_t a, b; uint8_t level, diag; } ash__spring;

/* Every array of the flattened grid (the arrays whose size depends on the room), one row
   each, in the order they are carved from the grid's one block: X(type, name, count, per,
   fill, regen). Adding an array is adding a row: the field, its share of the block (size
   checked for overflow with the rest), its first value and its copy into a regenerated grid
   all follow from it.
     count  what it is counted in (ash__grid_count): NODE every grid node, the padding
            included; CORE every core node (a list or the treap holds each node at most once);
            SPRING the consistent rule's springs (at most 4 per cell plus the outline); HASH
            the leaf hash's cells; KSCRATCH the force kernels' scratch (see >>forces)
     per    elements per count
     fill   the byte every element starts as, or ASH__NO_FILL (written before it is read)
     regen  1: ash__regenerate carries an active point's element into the finer grid
   The two state buffers (ash__buf, ASH__BUF_ARRAYS) follow the table's arrays in the block:
   NODE each, zero-filled, carried over. */
#define ASH__GRID_ARRAYS(X) \
    X(uint8_t,     level,      NODE,     1,  ASH__OUTSIDE, 1) /* level; INACTIVE, OUTSIDE */ \
    X(uint8_t,     flags,      NODE,     1,  0,            1) /* ASH__FLAG_* */ \
    X(uint8_t,     mark,       NODE,     1,  0,            0) /* scratch marks, kept zero */ \
    X(ash_real,    mass,       NODE,     1,  0,            1) \
    X(ash_real,    inv_mass,   NODE,     1,  0,            1) \
    X(ash_real,    mass_old,   NODE,     1,  ASH__NO_FILL, 1) /* before a re-lumping */ \
    X(ash_real,    area,       NODE,     1,  ASH__NO_FILL, 1) /* lumped share of the sheet, m^2 */ \
    X(uint8_t,     touched,    NODE,     1,  0,            1) /* touched a body in the last step */ \
    X(int32_t,     t_key,      CORE,     1,  ASH__NO_FILL, 0) /* treap of active points */ \
    X(int32_t,     t_left,     CORE,     1,  ASH__NO_FILL, 0) \
    X(int32_t,     t_right,    CORE,     1,  ASH__NO_FILL, 0) \
    X(int32_t,     t_stack,    CORE,     1,  ASH__NO_FILL, 0) \
    X(int32_t,     active,     CORE,     1,  ASH__NO_FILL, 0) /* active points in grid order */ \
    X(int32_t,     by_level,   CORE,     1,  ASH__NO_FILL, 0) /* the same, bucketed by level */ \
    X(int32_t,     work,       CORE,     1,  ASH__NO_FILL, 0) /* candidates of a batch */ \
    X(int32_t,     work2,      CORE,     1,  ASH__NO_FILL, 0) /* its re-run set */ \
    X(int32_t,     mesh_vid,   NODE,     1,  ASH__NO_FILL, 0) /* a mesh's node -> vertex */ \
    X(ash__undo,   undo,       CORE,     1,  ASH__NO_FILL, 0) /* level changes of a call */ \
    X(int32_t,     leaf,       CORE,     3,  ASH__NO_FILL, 0) /* leaf cells (i, j, level) */ \
    X(float,       leaf_box,   CORE,     6,  ASH__NO_FILL, 0) /* their bounds this sub-step */ \
    X(int32_t,     near_leaf,  CORE,     1,  ASH__NO_FILL, 0) /* the leaves given a box, in order */ \
    X(ash__spring, springs,    SPRING,   1,  ASH__NO_FILL, 0) /* consistent rule's springs */ \
    X(ash_real,    fx,         NODE,     1,  ASH__NO_FILL, 0) /* their scattered forces */ \
    X(ash_real,    fy,         NODE,     1,  ASH__NO_FILL, 0) \
    X(ash_real,    fz,         NODE,     1,  ASH__NO_FILL, 0) \
    X(ash_real,    wx,         NODE,     1,  0,            1) /* wind force on a mass this */ \
    X(ash_real,    wy,         NODE,     1,  0,            1) /* level-0 sub-step, N (>>wind) */ \
    X(ash_real,    wz,         NODE,     1,  0,            1) \
    X(int32_t,     hash_start, HASH,     1,  ASH__NO_FILL, 0) /* leaf hash: cell -> leaves */ \
    X(int32_t,     hash_items, CORE,     16, ASH__NO_FILL, 0) \
    X(uint16_t,    calm,       NODE,     1,  0,            1) /* coarsening: flat steps of the */ \
    X(uint8_t,     calm_lv,    NODE,     1,  0,            1) /* node's patch at this level */ \
    X(int32_t,     coarse_at,  NODE,     1,  0,            1) /* step its patch was removed at */ \
    X(uint8_t,     coarse_lv,  NODE,     1,  0,            1) /* the level it dropped to */ \
    X(uint8_t,     strikes,    NODE,     1,  0,            1) /* thrash cycles of its patch */ \
    X(double,      kscratch,   KSCRATCH, 1,  ASH__NO_FILL, 0) /* per-spring forces of a sub-step */ \
    X(int32_t,     kslot,      NODE,     1,  ASH__NO_FILL, 0) /* grid index -> slot in by_level */ \
    X(int32_t,     brow,       NODE,     1,  ASH__NO_FILL, 0) /* bending: grid index -> row */ \
    X(uint8_t,     rate,       NODE,     1,  0,            0) /* multirate: a mass's finest element */

#define ASH__NO_FILL (-1)
enum { ASH__PER_NODE, ASH__PER_CORE, ASH__PER_SPRING, ASH__PER_HASH, ASH__PER_KSCRATCH };
#define ASH__ONE(...) + 1
enum { ASH__GRID_ARRAY_COUNT = 0 ASH__GRID_ARRAYS(ASH__ONE) + 2 * (0 ASH__BUF_ARRAYS(ASH__ONE)) };
#undef ASH__ONE

/* The flattened grid: everything whose size depends on the room. */
typedef struct ash__grid {
    int room, core_w, core_h, pad, stride, rows;
    size_t nodes;            /* stride * rows, including the padding */
    size_t core_nodes;       /* core_w * core_h */
#define ASH__GRID_FIELD(type, name, count, per, fill, regen) type *name;
    ASH__GRID_ARRAYS(ASH__GRID_FIELD)
#undef ASH__GRID_FIELD
    ash__buf buf[2];
    int pending;             /* the buffers have their pending rows */
    int32_t t_root, t_free, t_count, t_high; /* t_free: -1 or head of the free chain */
    size_t undo_cap;
    int nleaf, leaf_valid;   /* leaf: built on demand for feature tests */
    int nnear;               /* near_leaf's count */
    int nsprings, springs_valid;
    int hash_dim[3];
    double hash_lo[3], hash_cell;
    void *block;             /* one allocation holds every array above */
    size_t block_size;
} ash__grid;

struct ash_sheet {
    ash_desc desc;
    ash_allocator al;
    double hx, hy, particle_mass, density;
    double k[ASH_MAX_LEVEL + 1], c[ASH_MAX_LEVEL + 1], dt[ASH_MAX_LEVEL + 1];
    double cos_tol[ASH_MAX_LEVEL + 1], cos_unsplit[ASH_MAX_LEVEL + 1]; /* split, flat tolerances */
    double rest[ASH_MAX_LEVEL + 1][ASH__DIRS];
    int32_t off[ASH_MAX_LEVEL + 1][ASH__DIRS];
    ash__grid g;
    int cur;                 /* g.buf[cur] holds the current state */
    int finest;
    int level_start[ASH_MAX_LEVEL + 2];
    size_t undo_n;
    /* snapshot of the active points at the start of a mutating call, for rollback */
    int32_t *snap_ij;
    ash_real *snap_state;
    size_t snap_cap, snap_n;
    int snap_room, snap_finest;
    double snap_time;
    ash__clamp *clamps;
    int nclamps, clamp_cap;
    double time;
    ash_stats stats;
    struct ash__body *bodies;
    int nbodies, bodies_cap;
    double feature_distance;
    struct ash__implicit *implicit; /* implicit solver state (>>implicit), NULL until used */
    int general_kernels;     /* 1: every force through the general gather (tests compare) */
    int wind;                /* the desc has aerodynamics (>>wind) */
    int feature_scan;        /* thin features: the list of near leaves up to this many, else
                                the hash (ASH__FEATURE_SCAN; tests compare the two) */
    struct ash__bending *bend; /* bending pair coefficients (>>bending), NULL without bending */
    struct ash__self *self;  /* self-collision scratch (>>self), NULL until used */
    double step_t0;          /* when this ash_step began (desc.clock), for desc.step_budget */
    char err[256];
    char garbage[160];       /* this step's first user callback that returned NaN or infinity */
};

/* Notes the first user callback of a step whose output (n numbers) is not finite: ash_step
   then refuses the step naming it, rather than reporting the divergence it causes. The
   callers are const queries of the state; the note is the step's, not the state's. */
static void ash__note_garbage(const ash_sheet *cs, const double *v, int n, const char *fmt, ...)
{
    ash_sheet *s = (ash_sheet *)cs;
    int k, bad = 0;
    for (k = 0; k < n; k++) bad |= !(v[k] == v[k] && v[k] - v[k] == 0.0);
    if (bad && !s->garbage[0]) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(s->garbage, sizeof s->garbage, fmt, ap);
        va_end(ap);
    }
}

static void ash__bodies_snapshot(ash_sheet *s, int restore);

static void *ash__alloc(const ash_allocator *al, size_t size)
{
    return al->alloc(al->user, size);
}
static void ash__free(const ash_allocator *al, void *p, size_t size)
{
    if (p) al->free(al->user, p, size);
}
static void *ash__default_alloc(void *user, size_t size) { (void)user; return ASH_MALLOC(size); }
static void ash__default_free(void *user, void *p, size_t size)
{
    (void)user; (void)size; ASH_FREE(p);
}
static double ash__default_clock(void *user)
{
    (void)user;
    return (double)clock() / (double)CLOCKS_PER_SEC;
}

/* Records the message of a failure on the sheet (and logs it); returns r for tail calls. */
static ash_result ash__say(char *msg, size_t cap, ash_result r, const char *fmt, ...);

/* Every call that can fail starts by clearing the last message: after a success it is "". */
static void ash__clear_error(const ash_sheet *cs);

static ash_result ash__fail(ash_sheet *s, ash_result r, const char *fmt, ...)
{
    if (s) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(s->err, sizeof s->err, fmt, ap);
        va_end(ap);
        if (s->desc.log) s->desc.log(s->desc.log_user, ASH_LOG_ERROR, s->err);
    }
    return r;
}

ASHDEF const char *ash_result_string(ash_result r)
{
    static const char *const msgs[] = {
#define ASH__MSG(name, msg) msg,
        ASH__RESULTS(ASH__MSG)
#undef ASH__MSG
    };
    if ((int)r < 0 || (int)r >= (int)ASH_RESULT_COUNT) return "unknown result";
    return msgs[r];
}

ASHDEF const char *ash_last_error(const ash_sheet *s) { return s ? s->err : "sheet is NULL"; }

/* The message is the calls' report, not the sheet's state: const queries clear it too. */
static void ash__clear_error(const ash_sheet *cs) { ((ash_sheet *)cs)->err[0] = 0; }

/* >>grid ------------------------------------------------------------------------------- */

static size_t ash__idx(const ash__grid *g, int i, int j)
{
    return (size_t)(j + g->pad) * (size_t)g->stride + (size_t)(i + g->pad);
}
static void ash__ij(const ash__grid *g, size_t idx, int *i, int *j)
{
    *i = (int)(idx % (size_t)g->stride) - g->pad;
    *j = (int)(idx / (size_t)g->stride) - g->pad;
}
static int ash__active(const ash__grid *g, size_t idx) { return g->level[idx] <= ASH_MAX_LEVEL; }
static size_t ash__clamp_idx(const ash__grid *g, const struct ash__clamp *cl);

/* Grid geometry at a room, with overflow checks: NULL-free arithmetic only. */
static ash_result ash__grid_geometry(int nx, int ny, int room, ash__grid *g)
{
    double w = (double)(nx - 1) * (double)(1 << room) + 1.0;
    double h = (double)(ny - 1) * (double)(1 << room) + 1.0;
    double pad = (double)(1 << room);
    double nodes = (w + 2.0 * pad) * (h + 2.0 * pad);
    /* 2^31 keeps int32 indices; the byte count is checked by the caller */
    if (nodes >= 2147483647.0) return ASH_ERR_SIZE;
    g->room = room;
    g->core_w = (int)w;
    g->core_h = (int)h;
    g->pad = 1 << room;
    g->stride = g->core_w + 2 * g->pad;
    g->rows = g->core_h + 2 * g->pad;
    g->nodes = (size_t)g->stride * (size_t)g->rows;
    g->core_nodes = (size_t)g->core_w * (size_t)g->core_h;
    return ASH_OK;
}

/* a * b + c, or 0 with *ok cleared if it does not fit in a size_t. */
static size_t ash__size_mad(size_t a, size_t b, size_t c, int *ok)
{
    if (b && a > ((size_t)-1 - c) / b) { *ok = 0; return 0; }
    return a * b + c;
}

/* How many units of a count kind (ASH__GRID_ARRAYS) the grid's geometry gives. Force-kernel
   scratch: 4 forward directions x (fx, fy, fz, len^2) per mass (paper rule), or 3 per spring
   (consistent rule). Leaf hash: 4 cells per core node and a sentinel, plus one spare. */
static size_t ash__grid_count(const ash__grid *g, int kind, int *ok)
{
    size_t c = g->core_nodes;
    size_t springs = ash__size_mad(4u, c, ash__size_mad(4u, (size_t)(g->core_w + g->core_h), 0, ok), ok);
    size_t per_mass = ash__size_mad(16u, c, 0, ok), per_spring = ash__size_mad(3u, springs, 0, ok);
    switch (kind) {
    case ASH__PER_NODE: return g->nodes;
    case ASH__PER_CORE: return c;
    case ASH__PER_SPRING: return springs;
    case ASH__PER_HASH: return ash__size_mad(4u, c, 2u, ok);
    case ASH__PER_KSCRATCH: return per_mass > per_spring ? per_mass : per_spring;
    }
    ASH_ASSERT(0);
    return 0;
}

/* One array of the grid's block: its element size and count (0: not allocated), its fill
   byte, whether a regeneration carries it, and its offset in the block. */
typedef struct ash__array { size_t elem, count, off; int fill, regen; } ash__array;

static void ash__array_add(ash__array *a, int *n, size_t *total, int *ok, size_t elem, size_t count, int fill, int regen)
{
    size_t bytes = ash__size_mad(elem, count, 63u, ok) & ~(size_t)63u; /* 64-byte aligned */
    a[*n].elem = elem; a[*n].count = count; a[*n].fill = fill; a[*n].regen = regen;
    a[*n].off = *total;
    *total = ash__size_mad(1u, *total, bytes, ok);
    (*n)++;
}

/* The grid's arrays in block order (ASH__GRID_ARRAYS, then each buffer's ASH__BUF_ARRAYS)
   with their offsets; returns the block's size, 0 if it would overflow (every size is
   checked here, once). */
static size_t ash__grid_layout(const ash__grid *g, ash__array *a)
{
    size_t total = 0;
    int n = 0, b, ok = 1;
#define ASH__LAYOUT(type, name, count, per, fill, regen) \
    ash__array_add(a, &n, &total, &ok, sizeof(type), \
                   ash__size_mad(ash__grid_count(g, ASH__PER_##count, &ok), per, 0, &ok), fill, regen);
    ASH__GRID_ARRAYS(ASH__LAYOUT)
#undef ASH__LAYOUT
    for (b = 0; b < 2; b++) {
#define ASH__LAYOUT_BUF(name, is_pending) \
        ash__array_add(a, &n, &total, &ok, sizeof(ash_real), (is_pending) && !g->pending ? 0 : g->nodes, 0, 1);
        ASH__BUF_ARRAYS(ASH__LAYOUT_BUF)
#undef ASH__LAYOUT_BUF
    }
    ASH_ASSERT(n == ASH__GRID_ARRAY_COUNT);
    return ok && total <= (size_t)-1 / 2 ? total : 0;
}

static void *ash__array_at(unsigned char *base, const ash__array *a)
{
    return a->count ? (void *)(base + a->off) : NULL;
}

/* Points every array of the grid into its block (a: ash__grid_layout's). */
static void ash__grid_carve(ash__grid *g, const ash__array *a)
{
    unsigned char *base = (unsigned char *)g->block;
    int n = 0, b;
#define ASH__CARVE(type, name, ...) g->name = (type *)ash__array_at(base, &a[n++]);
    ASH__GRID_ARRAYS(ASH__CARVE)
#undef ASH__CARVE
    for (b = 0; b < 2; b++) {
#define ASH__CARVE_BUF(name, pending) g->buf[b].name = (ash_real *)ash__array_at(base, &a[n++]);
        ASH__BUF_ARRAYS(ASH__CARVE_BUF)
#undef ASH__CARVE_BUF
    }
}

/* Allocates every room-sized array in one block, so a grid is allocated (and can fail) in one
   place, and gives each its first value. pending: allocate the buffers' pending rows. */
static ash_result ash__grid_alloc(const ash_allocator *al, ash__grid *g, int pending)
{
    ash__array a[ASH__GRID_ARRAY_COUNT];
    int k, i, j;
    g->pending = pending != 0;
    g->block_size = ash__grid_layout(g, a);
    if (!g->block_size) return ASH_ERR_SIZE;
    g->block = ash__alloc(al, g->block_size);
    if (!g->block) return ASH_ERR_NOMEM;
    ash__grid_carve(g, a);
    for (k = 0; k < ASH__GRID_ARRAY_COUNT; k++)
        if (a[k].fill != ASH__NO_FILL && a[k].count)
            memset((unsigned char *)g->block + a[k].off, a[k].fill, a[k].elem * a[k].count);
    for (j = 0; j < g->core_h; j++)
        for (i = 0; i < g->core_w; i++) g->level[ash__idx(g, i, j)] = ASH__INACTIVE;
    g->nleaf = g->leaf_valid = 0;
    g->nsprings = g->springs_valid = 0;
    g->undo_cap = g->core_nodes;
    g->t_root = g->t_free = -1;
    g->t_count = g->t_high = 0;
    return ASH_OK;
}

/* Copies node o of grid from (layout fa) into node n of grid to (layout ta): every array the
   table marks as carried, bit for bit. */
static void ash__grid_copy_node(const ash__grid *from, const ash__array *fa, ash__grid *to,
                                const ash__array *ta, size_t o, size_t n)
{
    const unsigned char *src = (const unsigned char *)from->block;
    unsigned char *dst = (unsigned char *)to->block;
    int k;
    for (k = 0; k < ASH__GRID_ARRAY_COUNT; k++)
        if (fa[k].regen && fa[k].count)
            memcpy(dst + ta[k].off + n * ta[k].elem, src + fa[k].off + o * fa[k].elem, fa[k].elem);
}

static void ash__grid_free(const ash_allocator *al, ash__grid *g)
{
    ash__free(al, g->block, g->block_size);
    g->block = NULL;
}

/* >>tree ------------------------------------------------------------------------------- */

/* A treap keyed by grid index: a binary search tree whose shape is fixed by a hash of each key
   (deterministic, no random state), so it stays balanced in expectation for any insertion
   order. Nodes live in arrays sized to the grid: inserting never allocates. */
static uint32_t ash__prio(int32_t key)
{
    uint32_t x = (uint32_t)key * 2654435761u;
    x ^= x >> 16; x *= 0x45d9f3bu; x ^= x >> 16;
    return x;
}

static int32_t ash__tree_rotate_right(ash__grid *g, int32_t n)
{
    int32_t l = g->t_left[n];
    g->t_left[n] = g->t_right[l];
    g->t_right[l] = n;
    return l;
}
static int32_t ash__tree_rotate_left(ash__grid *g, int32_t n)
{
    int32_t r = g->t_right[n];
    g->t_right[n] = g->t_left[r];
    g->t_left[r] = n;
    return r;
}

static int32_t ash__tree_new_node(ash__grid *g, int32_t key)
{
    int32_t n;
    /* removed nodes are chained through t_left and reused first */
    if (g->t_free >= 0) { n = g->t_free; g->t_free = g->t_left[n]; }
    else n = g->t_high++;
    g->t_key[n] = key;
    g->t_left[n] = g->t_right[n] = -1;
    return n;
}

static int32_t ash__tree_insert_at(ash__grid *g, int32_t n, int32_t key, int *added)
{
    if (n < 0) { *added = 1; return ash__tree_new_node(g, key); }
    if (key == g->t_key[n]) return n;
    if (key < g->t_key[n]) {
        g->t_left[n] = ash__tree_insert_at(g, g->t_left[n], key, added);
        if (ash__prio(g->t_key[g->t_left[n]]) > ash__prio(g->t_key[n])) n = ash__tree_rotate_right(g, n);
    } else {
        g->t_right[n] = ash__tree_insert_at(g, g->t_right[n], key, added);
        if (ash__prio(g->t_key[g->t_right[n]]) > ash__prio(g->t_key[n])) n = ash__tree_rotate_left(g, n);
    }
    return n;
}

/* Inserts key; returns 1 if it was added, 0 if already present. */
static int ash__tree_insert(ash__grid *g, int32_t key)
{
    int added = 0;
    ASH_ASSERT((size_t)g->t_count < g->core_nodes || g->t_free >= 0 || (size_t)g->t_high < g->core_nodes);
    g->t_root = ash__tree_insert_at(g, g->t_root, key, &added);
    if (added) {
        g->t_count++;
    }
    return added;
}

static int32_t ash__tree_remove_at(ash__grid *g, int32_t n, int32_t key, int *removed)
{
    if (n < 0) return n;
    if (key < g->t_key[n]) g->t_left[n] = ash__tree_remove_at(g, g->t_left[n], key, removed);
    else if (key > g->t_key[n]) g->t_right[n] = ash__tree_remove_at(g, g->t_right[n], key, removed);
    else {
        int32_t l = g->t_left[n], r = g->t_right[n];
        if (l < 0 || r < 0) {
            int32_t child = l < 0 ? r : l;
            g->t_left[n] = g->t_free; /* chain into the free list */
            g->t_free = n;
            *removed = 1;
            return child;
        }
        /* rotate the higher-priority child up, then remove from below */
        if (ash__prio(g->t_key[l]) > ash__prio(g->t_key[r])) {
            n = ash__tree_rotate_right(g, n);
            g->t_right[n] = ash__tree_remove_at(g, g->t_right[n], key, removed);
        } else {
            n = ash__tree_rotate_left(g, n);
            g->t_left[n] = ash__tree_remove_at(g, g->t_left[n], key, removed);
        }
    }
    return n;
}

/* Removes key; returns 1 if it was present. */
static int ash__tree_remove(ash__grid *g, int32_t key)
{
    int removed = 0;
    g->t_root = ash__tree_remove_at(g, g->t_root, key, &removed);
    if (removed) g->t_count--;
    return removed;
}

/* In-order walk into out (ascending keys); returns the count. The explicit stack is as large
   as the tree, so no depth can overflow it. */
static int ash__tree_inorder(const ash__grid *g, int32_t *out)
{
    int32_t n = g->t_root;
    int sp = 0, count = 0;
    while (n >= 0 || sp > 0) {
        while (n >= 0) { g->t_stack[sp++] = n; n = g->t_left[n]; }
        n = g->t_stack[--sp];
        out[count++] = g->t_key[n];
        n = g->t_right[n];
    }
    return count;
}


/* >>levels ----------------------------------------------------------------------------- */

/* The level-l tolerance of an angle test, degrees: base + l dS (THE MODEL: the split test's
   S + l dS, a patch's flatness U + l dS). */
static double ash__level_tolerance(const ash_sheet *s, double base, int l)
{
    return base + l * s->desc.split_angle_step;
}

/* A tolerance as the cosine ash__bent_beyond compares with; -2 (nothing is bent beyond it)
   from 180 degrees on. */
static double ash__cos_tolerance(double degrees)
{
    return degrees >= 180.0 ? -2.0 : cos(degrees * ASH__PI / 180.0);
}

/* Per-level spring constants, rest lengths and angle tolerances (see THE MODEL). */
static void ash__setup_levels(ash_sheet *s)
{
    int l, d;
    double diag = sqrt(s->hx * s->hx + s->hy * s->hy);
    for (l = 0; l <= ASH_MAX_LEVEL; l++) {
        double f = ldexp(1.0, -l);
        if (s->desc.rule == ASH_RULE_PAPER) {
            s->k[l] = s->desc.stiffness * ldexp(1.0, l);
            s->c[l] = s->desc.damping * ldexp(1.0, l);
        } else {
            s->k[l] = s->desc.stiffness;
            s->c[l] = s->desc.damping * f;
        }
        for (d = 0; d < ASH__DIRS; d++) {
            if (ash__dx[d] && ash__dy[d]) s->rest[l][d] = diag * f;
            else s->rest[l][d] = (ash__dx[d] ? s->hx : s->hy) * f;
        }
        s->dt[l] = s->desc.time_step / ((double)s->desc.substeps * ldexp(1.0, l));
        s->cos_tol[l] = ash__cos_tolerance(ash__level_tolerance(s, s->desc.split_angle, l));
        s->cos_unsplit[l] = ash__cos_tolerance(ash__level_tolerance(s, s->desc.unsplit_angle, l));
    }
}

/* Index offsets of each level's 8 lattice neighbours at the grid's current room. */
static void ash__setup_offsets(ash_sheet *s)
{
    int l, d;
    for (l = 0; l <= ASH_MAX_LEVEL; l++)
        for (d = 0; d < ASH__DIRS; d++) {
            int sp = l <= s->g.room ? 1 << (s->g.room - l) : 0;
            s->off[l][d] = (ash__dy[d] * s->g.stride + ash__dx[d]) * sp;
        }
}

/* Length of a level-l sub-step and of the finest tick (level max_level). */
static double ash__dt_level(const ash_sheet *s, int l) { return s->dt[l]; }

/* The coarsest level due at tick tau: level l moves with forces every 2^(max-l) ticks. */
static int ash__lmin(const ash_sheet *s, int64_t tau)
{
    int L = s->desc.max_level, n = 0;
    if (tau == 0) return 0;
    while (n < L && !(tau & 1)) { tau >>= 1; n++; }
    return L - n;
}

/* Rebuilds the in-order list of active points and the per-level buckets from the treap. */
static void ash__rebuild_lists(ash_sheet *s)
{
    ash__grid *g = &s->g;
    int n = ash__tree_inorder(g, g->active), k, l, counts[ASH_MAX_LEVEL + 2];
    g->leaf_valid = 0;
    g->springs_valid = 0;
    memset(counts, 0, sizeof counts);
    for (k = 0; k < n; k++) counts[g->level[g->active[k]]]++;
    s->level_start[0] = 0;
    s->finest = 0;
    for (l = 0; l <= ASH_MAX_LEVEL; l++) {
        s->level_start[l + 1] = s->level_start[l] + counts[l];
        if (counts[l]) s->finest = l;
    }
    memset(counts, 0, sizeof counts);
    for (k = 0; k < n; k++) {
        int lv = g->level[g->active[k]];
        g->by_level[s->level_start[lv] + counts[lv]++] = g->active[k];
    }
}

/* >>interpolate ------------------------------------------------------------------------ */

/* The hanging-node rule of THE MODEL, written once: a lattice point that is not active is a
   virtual point, interpolated from the points of the level below it that it lies between. */

/* log2 of the coarsest lattice spacing (in grid units) through (i, j): the point is born at
   level room - this. */
static inline int ash__lattice_shift(const ash__grid *g, int i, int j)
{
    int ti = ash__ctz(i, g->room), tj = ash__ctz(j, g->room);
    return ti < tj ? ti : tj;
}

/* The 4 corners of the cell with lower-left corner (i, j) and side sp, counter-clockwise. */
static inline void ash__cell_corners(int i, int j, int sp, int ci[4], int cj[4])
{
    ci[0] = i; cj[0] = j; ci[1] = i + sp; cj[1] = j;
    ci[2] = i + sp; cj[2] = j + sp; ci[3] = i; cj[3] = j + sp;
}

/* The parents of virtual point (i, j): an edge midpoint's 2 ends, a cell centre's 4 corners
   (counter-clockwise from the lower left), each of weight 1 / n. Returns n. */
static inline int ash__parents(const ash__grid *g, int i, int j, int pi[4], int pj[4])
{
    int t = ash__lattice_shift(g, i, j), sp = 1 << t, oi = (i >> t) & 1, oj = (j >> t) & 1;
    ASH_ASSERT(t < g->room);
    if (oi && oj) { ash__cell_corners(i - sp, j - sp, 2 * sp, pi, pj); return 4; }
    if (oi) { pi[0] = i - sp; pj[0] = j; pi[1] = i + sp; pj[1] = j; return 2; }
    pi[0] = i; pj[0] = j - sp; pi[1] = i; pj[1] = j + sp;
    return 2;
}

/* State (x, y, z, vx, vy, vz) of lattice point (i, j): the mass itself if active, otherwise
   the mean of its parents' states, recursively. Level-0 points are always active, so this
   ends. */
static void ash__state_at(const ash_sheet *s, const ash__buf *b, int i, int j, double out[6])
{
    const ash__grid *g = &s->g;
    size_t idx = ash__idx(g, i, j);
    int n, k, m, pi[4], pj[4];
    double acc[6] = {0, 0, 0, 0, 0, 0}, w;
    if (ash__active(g, idx)) {
        out[0] = b->x[idx]; out[1] = b->y[idx]; out[2] = b->z[idx];
        out[3] = b->vx[idx]; out[4] = b->vy[idx]; out[5] = b->vz[idx];
        return;
    }
    n = ash__parents(g, i, j, pi, pj);
    w = 1.0 / n;
    for (k = 0; k < n; k++) {
        double p[6];
        ash__state_at(s, b, pi[k], pj[k], p);
        for (m = 0; m < 6; m++) acc[m] += p[m];
    }
    for (k = 0; k < 6; k++) out[k] = acc[k] * w;
}

/* Calls fn(ctx, mass, weight) for each mass that lattice point (i, j) is made of, weight w
   shared as its interpolation shares it: itself if active, else its parents' masses with
   w / n each, recursively (a mass reached twice is reported twice). */
typedef void (*ash__support_fn)(void *ctx, size_t idx, double w);
static void ash__support(const ash__grid *g, int i, int j, double w, ash__support_fn fn, void *ctx)
{
    size_t idx = ash__idx(g, i, j);
    int n, k, pi[4], pj[4];
    if (ash__active(g, idx)) { fn(ctx, idx, w); return; }
    n = ash__parents(g, i, j, pi, pj);
    for (k = 0; k < n; k++) ash__support(g, pi[k], pj[k], w / n, fn, ctx);
}

/* Adds weight wq of mass q to the list idx / w of n entries, merging a repeat; returns the
   new count, or -1 if the list holds cap others already (q is dropped). */
static int ash__merge_weight(int32_t *idx, double *w, int n, int cap, size_t q, double wq)
{
    int k;
    for (k = 0; k < n; k++)
        if (idx[k] == (int32_t)q) { w[k] += wq; return n; }
    if (n >= cap) return -1;
    idx[n] = (int32_t)q;
    w[n] = wq;
    return n + 1;
}

/* Masses (with weights) that lattice point (i, j) is made of, repeats merged: at most 32,
   more are dropped (never seen: 4 is usual). */
typedef struct ash__mix { int n; int32_t idx[32]; double w[32]; } ash__mix;

static void ash__mix_put(void *ctx, size_t idx, double w)
{
    ash__mix *m = (ash__mix *)ctx;
    int n = ash__merge_weight(m->idx, m->w, m->n, 32, idx, w);
    if (n >= 0) m->n = n;
}
static void ash__mix_add(const ash_sheet *s, ash__mix *m, int i, int j, double w)
{
    ash__support(&s->g, i, j, w, ash__mix_put, m);
}

/* The masses grid point q is made of, with weights summing to 1. */
static void ash__mix_of(const ash_sheet *s, size_t q, ash__mix *m)
{
    int i, j;
    m->n = 0;
    ash__ij(&s->g, q, &i, &j);
    ash__mix_add(s, m, i, j, 1.0);
}

/* State of the lattice neighbour of idx in direction d at level lev; 0 if outside the sheet. */
static int ash__neighbour(const ash_sheet *s, const ash__buf *b, size_t idx, int lev, int d,
                          double out[6])
{
    const ash__grid *g = &s->g;
    size_t q = (size_t)((ptrdiff_t)idx + s->off[lev][d]);
    uint8_t lq = g->level[q];
    if (lq == ASH__OUTSIDE) return 0;
    if (lq != ASH__INACTIVE) {
        out[0] = b->x[q]; out[1] = b->y[q]; out[2] = b->z[q];
        out[3] = b->vx[q]; out[4] = b->vy[q]; out[5] = b->vz[q];
    } else {
        int i, j;
        ash__ij(g, q, &i, &j);
        ash__state_at(s, b, i, j, out);
    }
    return 1;
}

/* >>forces ----------------------------------------------------------------------------- */

/* The point update and the arms of the split test run once per mass per sub-step: inlined
   into their callers (GCC and Clang otherwise keep a call). */
#if defined(__GNUC__)
#define ASH__HOT static inline __attribute__((always_inline))
#else
#define ASH__HOT static inline
#endif

#ifdef __cplusplus
#define ASH__RESTRICT __restrict
#else
#define ASH__RESTRICT restrict
#endif
/* SSE2 spring kernel (x86-64 always has SSE2); ASH_NO_SIMD keeps the portable loop only. Both
   give the same bits, and the tests build both. */
#if defined(__SSE2__) && !defined(ASH_NO_SIMD)
#define ASH__SIMD 1
#include <emmintrin.h>
#else
#define ASH__SIMD 0
#endif

/* Adds the user's external force on the mass at idx to f. */
/* Unit normal of the surface at the mass idx: the cross product of its level's lattice
   tangents (central differences, one-sided at the sheet's border), so +axis_u x axis_v on the
   flat sheet; (0, 0, 0) where the tangents are parallel. */
static void ash__point_normal(const ash_sheet *s, const ash__buf *b, size_t idx, double n[3])
{
    const ash__grid *g = &s->g;
    int i, j, k, sp = 1 << (g->room - g->level[idx]);
    double a[6], c[6], tu[3], tv[3], len;
    ash__ij(g, idx, &i, &j);
    ash__state_at(s, b, i + sp < g->core_w ? i + sp : i, j, a);
    ash__state_at(s, b, i - sp >= 0 ? i - sp : i, j, c);
    for (k = 0; k < 3; k++) tu[k] = a[k] - c[k];
    ash__state_at(s, b, i, j + sp < g->core_h ? j + sp : j, a);
    ash__state_at(s, b, i, j - sp >= 0 ? j - sp : j, c);
    for (k = 0; k < 3; k++) tv[k] = a[k] - c[k];
    n[0] = tu[1] * tv[2] - tu[2] * tv[1];
    n[1] = tu[2] * tv[0] - tu[0] * tv[2];
    n[2] = tu[0] * tv[1] - tu[1] * tv[0];
    len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (k = 0; k < 3; k++) n[k] = len > 0 ? n[k] / len : 0;
}

/* The k of active point idx in ash_get_view (the active list is in grid order); -1 if none. */
static int ash__view_index(const ash_sheet *s, size_t idx)
{
    int lo = 0, hi = s->level_start[ASH_MAX_LEVEL + 1] - 1;
    while (lo <= hi) {
        int mid = lo + (hi - lo) / 2;
        size_t q = (size_t)s->g.active[mid];
        if (q == idx) return mid;
        if (q < idx) lo = mid + 1; else hi = mid - 1;
    }
    return -1;
}

static void ash__external_force(const ash_sheet *s, const ash__buf *b, size_t idx, double m, double t, double f[3])
{
    ash_force_point p;
    double fe[3] = {0, 0, 0};
    int i, j;
    ash__ij(&s->g, idx, &i, &j);
    p.u = (double)i / (double)(s->g.core_w - 1);
    p.v = (double)j / (double)(s->g.core_h - 1);
    p.mass = m;
    p.area = s->g.area[idx];
    ash__point_normal(s, b, idx, p.normal);
    p.pos[0] = b->x[idx]; p.pos[1] = b->y[idx]; p.pos[2] = b->z[idx];
    p.vel[0] = b->vx[idx]; p.vel[1] = b->vy[idx]; p.vel[2] = b->vz[idx];
    p.t = t;
    p.index = ash__view_index(s, idx);
    p.level = s->g.level[idx];
    s->desc.force(s->desc.force_user, &p, fe);
    ash__note_garbage(s, fe, 3, "desc.force returned (%g, %g, %g) N at (u, v) = (%g, %g), t = %g s", fe[0], fe[1], fe[2], p.u, p.v, t);
    f[0] += fe[0]; f[1] += fe[1]; f[2] += fe[2];
}

/* Force on the mass with state p (x, y, z, vx, vy, vz) from its spring to lattice point q
   (level byte lq, not OUTSIDE) with rest length rest. Returns 0, and no force, when the ends
   coincide: the spring has no direction and exerts nothing until they separate. */
static int ash__spring_term(const ash_sheet *s, const ash__buf *b, size_t q, uint8_t lq,
                            const double p[6], double rest, double k, double c, double f3[3])
{
    double qs[6], dx, dy, dz, len2, len, inv, ext, rate, f;
    if (lq != ASH__INACTIVE) { /* the common case: read the neighbour directly */
        qs[0] = b->x[q]; qs[1] = b->y[q]; qs[2] = b->z[q];
        qs[3] = b->vx[q]; qs[4] = b->vy[q]; qs[5] = b->vz[q];
    } else {
        int i, j;
        ash__ij(&s->g, q, &i, &j);
        ash__state_at(s, b, i, j, qs);
    }
    dx = qs[0] - p[0]; dy = qs[1] - p[1]; dz = qs[2] - p[2];
    len2 = dx * dx + dy * dy + dz * dz;
    if (!(len2 > 0.0)) return 0;
    len = sqrt(len2);
    inv = 1.0 / len;
    dx *= inv; dy *= inv; dz *= inv;
    ext = len - rest;
    rate = (qs[3] - p[3]) * dx + (qs[4] - p[4]) * dy + (qs[5] - p[5]) * dz;
    f = k * ext + c * rate;
    f3[0] = f * dx; f3[1] = f * dy; f3[2] = f * dz;
    return 1;
}

static inline void ash__load_state(const ash__buf *b, size_t idx, double p[6])
{
    p[0] = b->x[idx]; p[1] = b->y[idx]; p[2] = b->z[idx];
    p[3] = b->vx[idx]; p[4] = b->vy[idx]; p[5] = b->vz[idx];
}

struct ash__bending;
static void ash__bend_force(const struct ash__bending *bd, const ash__buf *b, int r, size_t i, ash__acc f[3]);

/* Adds bending, gravity, drag and the external force to the spring forces gathered in f, and
   turns the sum into the acceleration a. */
static inline void ash__accel_finish(const ash_sheet *s, const ash__buf *b, size_t idx, const double p[6],
                                     double t, ash__acc fx, ash__acc fy, ash__acc fz, double a[3])
{
    const double m = s->g.mass[idx], im = s->g.inv_mass[idx];
    if (s->bend) {
        ash__acc f[3];
        f[0] = fx; f[1] = fy; f[2] = fz;
        ash__bend_force(s->bend, b, s->g.brow[idx], idx, f);
        fx = f[0]; fy = f[1]; fz = f[2];
    }
    ASH__ACC_ADD(fx, m * (s->desc.gravity[0] - s->desc.drag * p[3]));
    ASH__ACC_ADD(fy, m * (s->desc.gravity[1] - s->desc.drag * p[4]));
    ASH__ACC_ADD(fz, m * (s->desc.gravity[2] - s->desc.drag * p[5]));
    if (s->wind) { ASH__ACC_ADD(fx, s->g.wx[idx]); ASH__ACC_ADD(fy, s->g.wy[idx]); ASH__ACC_ADD(fz, s->g.wz[idx]); }
    if (s->desc.force) {
        double fe[3] = {0, 0, 0};
        ash__external_force(s, b, idx, m, t, fe);
        ASH__ACC_ADD(fx, fe[0]); ASH__ACC_ADD(fy, fe[1]); ASH__ACC_ADD(fz, fe[2]);
    }
    a[0] = ASH__ACC_GET(fx) * im;
    a[1] = ASH__ACC_GET(fy) * im;
    a[2] = ASH__ACC_GET(fz) * im;
}

/* Acceleration of the mass at idx (level lev) from the state in b at time t: its level's 8
   springs in direction order, gravity and the external force. Returns the springs evaluated.
   This is the general gather: any neighbour (virtual, other level, outside). */
static int ash__accel(const ash_sheet *s, const ash__buf *b, size_t idx, int lev, double t,
                      double a[3])
{
    const ash__grid *g = &s->g;
    const double k = s->k[lev], c = s->c[lev];
    const int32_t *off = s->off[lev];
    const double *rest = s->rest[lev];
    double p[6];
    ash__acc fx, fy, fz;
    int d, n = 0;
    ash__load_state(b, idx, p);
    ASH__ACC_ZERO(fx); ASH__ACC_ZERO(fy); ASH__ACC_ZERO(fz);
    for (d = 0; d < ASH__DIRS; d++) {
        size_t q = (size_t)((ptrdiff_t)idx + off[d]);
        uint8_t lq = g->level[q];
        double f3[3];
        if (lq == ASH__OUTSIDE || !ash__spring_term(s, b, q, lq, p, rest[d], k, c, f3)) continue;
        ASH__ACC_ADD(fx, f3[0]); ASH__ACC_ADD(fy, f3[1]); ASH__ACC_ADD(fz, f3[2]);
        n++;
    }
    ash__accel_finish(s, b, idx, p, t, fx, fy, fz, a);
    return n;
}

/* The fast path of the paper rule. A spring between two masses of one level is evaluated once,
   from its lower end, by ash__level_springs; the upper end's gather takes the negation. Seen from
   either end dx, the rate and f * dx negate exactly (no fused multiply-add: -ffp-contract=off),
   and each gather adds the same terms in the same direction order as ash__accel, so the sums,
   and the results, are bit-identical to the general gather's, at half the square roots and
   divisions, and the spring pass runs over contiguous rows. kscratch holds, for each forward
   direction 0, 2, 4, 6 (dir = d / 2), four arrays of core_nodes doubles: the force on the lower
   end (x, y, z) and len^2 (a spring with len^2 not > 0 is skipped, as in ash__spring_term),
   indexed by the mass's position in by_level (kslot). */
static double *ash__kforce(const ash__grid *g, int dir)
{
    return g->kscratch + (size_t)dir * 4u * g->core_nodes;
}

/* One forward direction's springs from a run of n level-lev masses p0, p0 + sp, ... (one row of
   the level) to their neighbours at +qoff: force on the run's mass into out[t], out[cn + t],
   out[2 cn + t] and len^2 into out[3 cn + t], for neighbours of level lev only (the gather reads
   no other slot). Returns 1 if one of those len^2 is not > 0. */
static int ash__spring_run(const ash__buf *b, const uint8_t *level, int lev, ptrdiff_t p0,
                           ptrdiff_t sp, ptrdiff_t qoff, int n, double k, double c, double rest,
                           double *ASH__RESTRICT out, size_t cn)
{
    const ash_real *ASH__RESTRICT x = b->x, *ASH__RESTRICT y = b->y, *ASH__RESTRICT z = b->z;
    const ash_real *ASH__RESTRICT vx = b->vx, *ASH__RESTRICT vy = b->vy, *ASH__RESTRICT vz = b->vz;
    int t, flat = 0;
    for (t = 0; t < n; t++) {
        ptrdiff_t p = p0 + t * sp, q = p + qoff;
        double dx, dy, dz, len2, len, inv, rate, f;
        if (level[q] != lev) continue;
        dx = (double)x[q] - (double)x[p]; dy = (double)y[q] - (double)y[p];
        dz = (double)z[q] - (double)z[p];
        len2 = dx * dx + dy * dy + dz * dz; len = sqrt(len2); inv = 1.0 / len;
        dx *= inv; dy *= inv; dz *= inv;
        rate = ((double)vx[q] - (double)vx[p]) * dx + ((double)vy[q] - (double)vy[p]) * dy +
               ((double)vz[q] - (double)vz[p]) * dz;
        f = k * (len - rest) + c * rate;
        out[t] = f * dx; out[cn + t] = f * dy; out[2 * cn + t] = f * dz; out[3 * cn + t] = len2;
        flat |= !(len2 > 0.0);
    }
    return flat;
}

#if ASH__SIMD
/* ash__spring_run for sp = 1 and double storage, two springs at a time through SSE2: the same
   IEEE operations in the same order as the scalar loop (no fused multiply-add exists in SSE2),
   so the same bits. It computes every neighbour, of any level (the loads stay inside the grid's
   padding), and returns 1 if any len^2 is not > 0; the scalar loop takes an odd last spring. */
static int ash__spring_run_sse2(const ash__buf *b, const uint8_t *level, int lev, ptrdiff_t p0,
                                ptrdiff_t qoff, int n, double k, double c, double rest,
                                double *ASH__RESTRICT out, size_t cn)
{
    const double *x = (const double *)(const void *)b->x + p0, *y = (const double *)(const void *)b->y + p0;
    const double *z = (const double *)(const void *)b->z + p0, *vx = (const double *)(const void *)b->vx + p0;
    const double *vy = (const double *)(const void *)b->vy + p0, *vz = (const double *)(const void *)b->vz + p0;
    const __m128d one = _mm_set1_pd(1.0), zero = _mm_setzero_pd(), kk = _mm_set1_pd(k);
    const __m128d cc = _mm_set1_pd(c), rr = _mm_set1_pd(rest);
    int t, ok = 3;
    for (t = 0; t + 2 <= n; t += 2) {
        __m128d dx = _mm_sub_pd(_mm_loadu_pd(x + t + qoff), _mm_loadu_pd(x + t));
        __m128d dy = _mm_sub_pd(_mm_loadu_pd(y + t + qoff), _mm_loadu_pd(y + t));
        __m128d dz = _mm_sub_pd(_mm_loadu_pd(z + t + qoff), _mm_loadu_pd(z + t));
        __m128d len2 = _mm_add_pd(_mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy)), _mm_mul_pd(dz, dz));
        __m128d len = _mm_sqrt_pd(len2), inv = _mm_div_pd(one, len), rate, f;
        dx = _mm_mul_pd(dx, inv); dy = _mm_mul_pd(dy, inv); dz = _mm_mul_pd(dz, inv);
        rate = _mm_add_pd(
            _mm_add_pd(_mm_mul_pd(_mm_sub_pd(_mm_loadu_pd(vx + t + qoff), _mm_loadu_pd(vx + t)), dx),
                       _mm_mul_pd(_mm_sub_pd(_mm_loadu_pd(vy + t + qoff), _mm_loadu_pd(vy + t)), dy)),
            _mm_mul_pd(_mm_sub_pd(_mm_loadu_pd(vz + t + qoff), _mm_loadu_pd(vz + t)), dz));
        f = _mm_add_pd(_mm_mul_pd(kk, _mm_sub_pd(len, rr)), _mm_mul_pd(cc, rate));
        _mm_storeu_pd(out + t, _mm_mul_pd(f, dx));
        _mm_storeu_pd(out + cn + t, _mm_mul_pd(f, dy));
        _mm_storeu_pd(out + 2 * cn + t, _mm_mul_pd(f, dz));
        _mm_storeu_pd(out + 3 * cn + t, len2);
        ok &= _mm_movemask_pd(_mm_cmpgt_pd(len2, zero));
    }
    return (ok != 3) | ash__spring_run(b, level, lev, p0 + t, 1, qoff, n - t, k, c, rest, out + t, cn);
}
#endif

/* One forward direction's springs of a run: the SSE2 kernel where it applies. */
static int ash__spring_run_any(const ash__buf *b, const uint8_t *level, int lev, ptrdiff_t p0,
                               ptrdiff_t sp, ptrdiff_t qoff, int n, double k, double c, double rest,
                               double *out, size_t cn)
{
#if ASH__SIMD
    if (sp == 1 && sizeof(ash_real) == sizeof(double))
        return ash__spring_run_sse2(b, level, lev, p0, qoff, n, k, c, rest, out, cn);
#endif
    return ash__spring_run(b, level, lev, p0, sp, qoff, n, k, c, rest, out, cn);
}

/* 1 if a spring of the run (at out, see ash__spring_run) joins two level-lev masses whose ends
   coincide. */
static int ash__run_has_flat_spring(const ash__grid *g, ptrdiff_t p0, ptrdiff_t sp, ptrdiff_t qoff,
                                    int n, int lev, const double *out)
{
    int t;
    for (t = 0; t < n; t++)
        if (g->level[p0 + t * sp + qoff] == lev && !(out[3 * g->core_nodes + t] > 0.0)) return 1;
    return 0;
}

/* Evaluates the springs among the masses of level lev once each (see ash__kforce). Returns 1
   if one of them has coincident ends, so the gather must test len^2 (rare: a collapsed sheet). */
static int ash__level_springs(ash_sheet *s, const ash__buf *b, int lev)
{
    ash__grid *g = &s->g;
    const int32_t *list = g->by_level;
    int k0 = s->level_start[lev], end = s->level_start[lev + 1], k1, d, flat = 0;
    ptrdiff_t sp = (ptrdiff_t)1 << (g->room - lev);
    for (k1 = k0; k1 < end; k1++) g->kslot[list[k1]] = k1;
    while (k0 < end) { /* runs: consecutive masses of one row of the level */
        k1 = k0 + 1;
        while (k1 < end && list[k1] == list[k1 - 1] + sp) k1++;
        for (d = 0; d < ASH__DIRS; d += 2) {
            double *out = ash__kforce(g, d >> 1) + k0;
            if (ash__spring_run_any(b, g->level, lev, list[k0], sp, s->off[lev][d], k1 - k0,
                                    s->k[lev], s->c[lev], s->rest[lev][d], out, g->core_nodes) > 0)
                flat |= ash__run_has_flat_spring(g, list[k0], sp, s->off[lev][d], k1 - k0, lev, out);
        }
        k0 = k1;
    }
    return flat;
}

/* One term of ash__accel_fast, direction d (a constant at each use, so the parity tests fold):
   the same-level spring from kscratch (negated from the upper end), else the general term.
   checked: test len^2 (some same-level spring of the sub-step has coincident ends). */
#define ASH__GATHER(d)                                                                          \
    do {                                                                                        \
        size_t q_ = (size_t)((ptrdiff_t)idx + off[d]);                                          \
        uint8_t lq_ = g->level[q_];                                                             \
        double f3_[3];                                                                          \
        if (lq_ == ASH__OUTSIDE) break;                                                         \
        if (lq_ == lev) {                                                                       \
            const double *kf_ = g->kscratch + (size_t)((d) >> 1) * 4u * cn;                     \
            size_t sl_ = ((d) & 1) ? (size_t)g->kslot[q_] : slot;                               \
            if (checked && !(kf_[3 * cn + sl_] > 0.0)) break;                                   \
            if ((d) & 1) { f3_[0] = -kf_[sl_]; f3_[1] = -kf_[cn + sl_]; f3_[2] = -kf_[2 * cn + sl_]; } \
            else { f3_[0] = kf_[sl_]; f3_[1] = kf_[cn + sl_]; f3_[2] = kf_[2 * cn + sl_]; }     \
        } else if (!ash__spring_term(s, b, q_, lq_, p, rest[d], k, c, f3_)) {                   \
            break;                                                                              \
        }                                                                                       \
        ASH__ACC_ADD(fx, f3_[0]); ASH__ACC_ADD(fy, f3_[1]); ASH__ACC_ADD(fz, f3_[2]);           \
        n++;                                                                                    \
    } while (0)

static int ash__all_neighbours_at(const ash__grid *g, size_t idx, const int32_t *off, int lev)
{
    const uint8_t *l = g->level;
    const ptrdiff_t i = (ptrdiff_t)idx;
    return (l[i + off[0]] == lev) & (l[i + off[1]] == lev) & (l[i + off[2]] == lev) &
           (l[i + off[3]] == lev) & (l[i + off[4]] == lev) & (l[i + off[5]] == lev) &
           (l[i + off[6]] == lev) & (l[i + off[7]] == lev);
}

/* ash__accel with the springs to same-level masses read from ash__level_springs. */
static int ash__accel_fast(const ash_sheet *s, const ash__buf *b, size_t idx, int lev, double t,
                           int checked, double a[3])
{
    const ash__grid *g = &s->g;
    const double k = s->k[lev], c = s->c[lev];
    const int32_t *off = s->off[lev];
    const double *rest = s->rest[lev];
    const size_t cn = g->core_nodes, slot = (size_t)g->kslot[idx];
    double p[6];
    ash__acc fx, fy, fz;
    int n = 0;
    ash__load_state(b, idx, p);
    ASH__ACC_ZERO(fx); ASH__ACC_ZERO(fy); ASH__ACC_ZERO(fz);
    if (!checked && ash__all_neighbours_at(g, idx, off, lev)) { /* the interior of a level */
#define ASH__PAIR(d)                                                                            \
        do {                                                                                    \
            const double *kf = g->kscratch + (size_t)(d) * 2u * cn;                             \
            size_t up = (size_t)g->kslot[(ptrdiff_t)idx + off[(d) + 1]];                        \
            ASH__ACC_ADD(fx, kf[slot]); ASH__ACC_ADD(fy, kf[cn + slot]); ASH__ACC_ADD(fz, kf[2 * cn + slot]); \
            ASH__ACC_ADD(fx, -kf[up]); ASH__ACC_ADD(fy, -kf[cn + up]); ASH__ACC_ADD(fz, -kf[2 * cn + up]); \
        } while (0)
        ASH__PAIR(0); ASH__PAIR(2); ASH__PAIR(4); ASH__PAIR(6);
#undef ASH__PAIR
        n = ASH__DIRS;
    } else {
        ASH__GATHER(0); ASH__GATHER(1); ASH__GATHER(2); ASH__GATHER(3);
        ASH__GATHER(4); ASH__GATHER(5); ASH__GATHER(6); ASH__GATHER(7);
    }
    ash__accel_finish(s, b, idx, p, t, fx, fy, fz, a);
    return n;
}
#undef ASH__GATHER

/* >>integrate -------------------------------------------------------------------------- */

/* Time integration in one place: the integrators' traits, their stability bounds, explicit
   Euler's pending velocity changes and the point update that every integrator and rule moves
   a mass with. The callers gather the forces (>>forces: the paper's per-level springs,
   >>springs: the consistent rule's leaf springs, >>implicit: a linear solve) and hand each
   mass its velocity change. */

/* Stability of one mode of squared angular frequency w2 and damping time tau = c / k at step
   dt (Jury conditions on the 2x2 update, see ash__stable_at). */
static int ash__forward_euler_stable(double w2, double dt, double tau)
{
    return dt < tau && w2 * dt * (2.0 * tau - dt) < 4.0;
}
static int ash__symplectic_euler_stable(double w2, double dt, double tau)
{
    return w2 * dt * (dt + 2.0 * tau) < 4.0;
}

/* What the library needs to know of an integrator, one row per ash_integrator in order (its
   name: ash__integrator_names, with the desc table):
     pending    a mass moves at its old velocity until its period ends and takes the velocity
                change then, kept until then in the buffers' pending rows (forward Euler);
                otherwise the velocity changes first and the mass moves with it
     multirate  steps through the sub-step loop (ash__substep: under the paper's rule level l
                every T / 2^l, under the consistent rule every mass at the finest sub-step);
                otherwise all points take one coupled step of T / substeps (>>implicit)
     stable     the stability test of one mode (ash__stable_at); NULL: stable at any step, so
                there is no bound, check_stability does not apply and substeps 0 means 1 */
typedef struct ash__integrator_traits {
    int pending, multirate;
    int (*stable)(double w2, double dt, double tau);
} ash__integrator_traits;

static const ash__integrator_traits ash__integrators[] = {
    {1, 1, ash__forward_euler_stable},    /* ASH_EXPLICIT_EULER */
    {0, 1, ash__symplectic_euler_stable}, /* ASH_SYMPLECTIC_EULER */
    {0, 0, NULL}                          /* ASH_IMPLICIT_EULER */
};
typedef char ash__integrators_cover_the_enum[sizeof ash__integrators / sizeof ash__integrators[0] ==
                                             ASH_INTEGRATOR_COUNT ? 1 : -1];

static const ash__integrator_traits *ash__integ(const ash_sheet *s)
{
    return &ash__integrators[s->desc.integrator];
}

/* Gershgorin's bound on the bending stiffness a mass of level l feels (2 sum |q| of its row,
   N/m): a uniform lattice's interior row has 2 B A (10 / hu^4 + 10 / hv^4 + 1.5 / (hu hv)^2);
   edge rows and the cubic prolongation at level borders raise a row's sum by up to a fifth
   (measured in development on random refinements), so the bound takes half again. */
static double ash__bend_stiffness_bound(const ash_desc *d, int l)
{
    double hu = d->size_x / (d->nx - 1) * ldexp(1.0, -l), hv = d->size_y / (d->ny - 1) * ldexp(1.0, -l);
    return 1.5 * 2.0 * d->bending * hu * hv *
           (10.0 / (hu * hu * hu * hu) + 10.0 / (hv * hv * hv * hv) + 2.0 / (hu * hu * hv * hv));
}

#define ASH__LATTICE_W2 12.5 /* the consistent rule's largest w^2, in k / (level-l cell mass) */

/* Is level-0 sub-step dt inside the integrator's stability region at every level? For a mode
   of frequency w and damping rate g = (c/k) w^2 (dashpots along the springs), forward Euler
   needs dt < c/k and w^2 dt (2 c/k - dt) < 4; symplectic Euler needs w^2 dt (dt + 2 c/k) < 4
   (Jury conditions on the 2x2 update). w^2 is bounded by Gershgorin: 2 max(sum of k at a
   mass / m). */
/* The desc has aerodynamics: air, and a coefficient for it to act through. */
static int ash__has_wind(const ash_desc *d)
{
    return d->air_density > 0 && (d->wind_drag > 0 || d->wind_lift > 0);
}

/* The damping rate the wind adds to a mass, 1/s: dF/dv of a plate across the flow is
   rho C A |u|, over the mass of that area. The bound takes |u| = |desc.wind|: gusts from
   desc.wind_fn and the sheet's own speed are not in it. */
static double ash__wind_rate(const ash_desc *d)
{
    double w = sqrt(d->wind[0] * d->wind[0] + d->wind[1] * d->wind[1] + d->wind[2] * d->wind[2]);
    if (!ash__has_wind(d)) return 0;
    return d->air_density * (d->wind_drag + d->wind_lift) * w * d->size_x * d->size_y / d->mass;
}

static int ash__stable_at(const ash_desc *d, double dt0)
{
    const ash__integrator_traits *it = &ash__integrators[d->integrator];
    double hx = d->size_x / (d->nx - 1), hy = d->size_y / (d->ny - 1);
    double m_paper = d->mass / ((double)d->nx * d->ny);
    double m_cell = d->mass / (d->size_x * d->size_y) * hx * hy;
    double drag = d->drag + ash__wind_rate(d);
    int l;
    if (!it->stable) return 1;
    for (l = 0; l <= d->max_level; l++) {
        double dt = dt0 * ldexp(1.0, -l), ksum, m, w2, wb2, tau, border = 1.0;
        if (d->rule == ASH_RULE_PAPER) {
            ksum = 8.0 * d->stiffness * ldexp(1.0, l);
            m = m_paper;
            w2 = 2.0 * ksum / m;
        } else {
            /* Symplectic Euler: the lattice's largest w^2 itself, not Gershgorin's 64 k / m_l
               for a quarter-cell mass feeling all 8 springs: over uniform sheets and random
               refinements (corners and edges refined too) the largest eigenvalue of M^-1 K,
               found by power iteration in development, is 11.34 k / m_l at a sheet's corner (a
               quarter-cell mass on 3 springs), 7.9-10.8 elsewhere, 11.8 with 10 % stretch; 12.5
               bounds them, and tests/test_multirate.c checks both sides (stable at the automatic
               count, not at three quarters of it). Forward Euler keeps Gershgorin's margin: a
               stretched sheet's transverse modes have stiffness but no dashpot, which forward
               Euler amplifies (examples/crease_lift.ini diverges at step 26 on the lattice
               bound's 11 sub-steps; bench_limits finds 14 the smallest stable count). Multirate
               stepping pays at level borders: an undamped free sheet with a patch refined by
               two or three levels gains energy steadily at up to 1.5 and 2 times the uniform
               sheet's smallest stable count (the resonance of asynchronous integrators), so the
               sub-step's undamped bound 2 / w shrinks by 1 + (levels a sheet can span) / 3
               (tests/test_bending.c's crumpled sheet and tests/test_multirate.c check it over
               10,000 sub-steps). Where the dashpots set the bound (w tau >> 1) the sub-step is
               already far below 2 / w, so the margin does not apply there. */
            border = it->pending ? 1.0 : 1.0 + (d->max_level - (d->coarsen ? 0 : d->start_level)) / 3.0;
            m = m_cell * ldexp(1.0, -2 * l);
            w2 = (it->pending ? 64.0 : ASH__LATTICE_W2) * d->stiffness / m;
        }
        wb2 = ash__bend_stiffness_bound(d, l) / (d->rule == ASH_RULE_PAPER ? m : 0.25 * m);
        w2 += wb2;
        tau = d->damping / d->stiffness * (d->rule == ASH_RULE_PAPER ? 1.0 : ldexp(1.0, -l));
        if (!(drag * dt < 1.0)) return 0; /* drag alone: |1 - drag dt| < 1, with margin */
        if (!it->stable(w2, dt, tau)) return 0;
        if (border > 1.0 && !it->stable(w2 * border * border, dt, 0.0)) return 0; /* the multirate margin, undamped */
        /* a bending mode out of the plane has no dashpot (the springs' act along them), only
           drag: damping rate drag, so tau = drag / w^2 (forward Euler needs drag > 0) */
        if (wb2 > 0 && !it->stable(wb2, dt, drag / wb2)) return 0;
    }
    return 1;
}

ASHDEF double ash_stable_substep(const ash_desc *d)
{
    double lo = 0.0, hi = 1.0;
    int it;
    if (!d || d->nx < 2 || d->ny < 2 || !(d->mass > 0) || !(d->stiffness > 0)) return 0.0;
    if ((int)d->integrator < 0 || (int)d->integrator >= ASH_INTEGRATOR_COUNT) return 0.0;
    if (!ash__stable_at(d, 1e-12)) return 0.0;
    while (ash__stable_at(d, hi) && hi < 1e6) hi *= 2.0;
    for (it = 0; it < 80; it++) {
        double mid = 0.5 * (lo + hi);
        if (ash__stable_at(d, mid)) lo = mid;
        else hi = mid;
    }
    return lo;
}

/* Explicit Euler's pending velocity changes (the buffers' pending rows; NULL for the other
   integrators, where these do nothing). A mass whose state is set from outside its update (a
   clamp, a new or restored mass) owes nothing. */
static void ash__pending_clear(ash__buf *b, size_t i)
{
    if (b->px) b->px[i] = b->py[i] = b->pz[i] = 0;
}

/* The change is an impulse per mass: when a mass is re-lumped it keeps the impulse it is owed. */
static void ash__pending_scale(ash__buf *b, size_t i, double f)
{
    if (b->px) { b->px[i] *= f; b->py[i] *= f; b->pz[i] *= f; }
}

/* The velocity of i with its pending change taken now, which is cleared: a contact must answer
   the velocity the mass is owed, or a mass with a long period would carry an approaching
   velocity into its next sub-step. */
static void ash__pending_take(ash__buf *b, size_t i, double v[3])
{
    v[0] = b->vx[i]; v[1] = b->vy[i]; v[2] = b->vz[i];
    if (!b->px) return;
    v[0] += b->px[i]; v[1] += b->py[i]; v[2] += b->pz[i];
    ash__pending_clear(b, i);
}
static void ash__pending_fold(ash__buf *b, size_t i)
{
    double v[3];
    ash__pending_take(b, i, v);
    b->vx[i] = v[0]; b->vy[i] = v[1]; b->vz[i] = v[2];
}

/* The point update of every integrator and rule: mass i moves over dtf seconds from buffer a
   into b with the velocity change dv (its acceleration times its own step) that its forces
   gave at the start of the sub-step. due: it felt forces there (dv is zero otherwise); ends:
   its period ends with this sub-step (single-rate callers pass 1 for both). */
ASH__HOT void ash__point_update(const ash_sheet *s, const ash__buf *a, ash__buf *b, size_t i,
                               const double dv[3], int due, int ends, double dtf)
{
    double vx = a->vx[i], vy = a->vy[i], vz = a->vz[i];
    if (ash__integ(s)->pending) {
        double px = due ? dv[0] : a->px[i], py = due ? dv[1] : a->py[i], pz = due ? dv[2] : a->pz[i];
        b->x[i] = a->x[i] + vx * dtf;
        b->y[i] = a->y[i] + vy * dtf;
        b->z[i] = a->z[i] + vz * dtf;
        if (ends) {
            b->vx[i] = vx + px; b->vy[i] = vy + py; b->vz[i] = vz + pz;
            b->px[i] = b->py[i] = b->pz[i] = 0;
        } else {
            b->vx[i] = vx; b->vy[i] = vy; b->vz[i] = vz;
            b->px[i] = px; b->py[i] = py; b->pz[i] = pz;
        }
        return;
    }
    vx += dv[0]; vy += dv[1]; vz += dv[2];
    b->vx[i] = vx; b->vy[i] = vy; b->vz[i] = vz;
    b->x[i] = a->x[i] + vx * dtf;
    b->y[i] = a->y[i] + vy * dtf;
    b->z[i] = a->z[i] + vz * dtf;
}

static void ash__advance_consistent(ash_sheet *s, double t, double dtf);
static void ash__advance_multirate(ash_sheet *s, int lmin, double t, double dtf);

/* The consistent rule under symplectic Euler steps every spring and bending pair at its own
   level's sub-step (>>multirate); under forward Euler every mass at the finest. */
static int ash__multirate(const ash_sheet *s)
{
    return s->desc.rule == ASH_RULE_CONSISTENT && s->desc.integrator == ASH_SYMPLECTIC_EULER;
}

/* Moves the masses of list[0..n) one sub-step (tau -> tau + h ticks, dtf seconds) from the
   current buffer into the other. A mass at level l is due (feels forces) when tau is a multiple
   of its period 2^(max-l); between due times it moves at its last velocity (Section 4.1). */
static void ash__advance(ash_sheet *s, const int32_t *list, int n, int lmin, int64_t tau,
                         int64_t h, double t, double dtf)
{
    ash__grid *g = &s->g;
    const ash__buf *a = &g->buf[s->cur];
    ash__buf *b = &g->buf[s->cur ^ 1];
    int L = s->desc.max_level, k;
    int64_t evals = 0;
    /* the fast gather needs every due level's spring pass: whole sub-steps only (re-runs after
       a refinement touch a few masses and take the general gather) */
    int fast = !s->general_kernels && list == g->active && n == s->level_start[ASH_MAX_LEVEL + 1];
    int flat = 0;
    if (s->desc.rule == ASH_RULE_CONSISTENT) {
        if (ash__multirate(s)) ash__advance_multirate(s, lmin, t, dtf);
        else ash__advance_consistent(s, t, dtf);
        return;
    }
    if (fast)
        for (k = lmin; k <= s->finest; k++) flat |= ash__level_springs(s, a, k);
    for (k = 0; k < n; k++) {
        size_t i = (size_t)list[k];
        int lev = g->level[i];
        double dv[3] = {0, 0, 0};
        int due = lev >= lmin;
        int ends = ((tau + h) & (((int64_t)1 << (L - lev)) - 1)) == 0;
        if (g->flags[i] & ASH__FLAG_CLAMPED) continue;
        if (due) {
            double dtl = ash__dt_level(s, lev);
            evals += fast ? ash__accel_fast(s, a, i, lev, t, flat, dv) : ash__accel(s, a, i, lev, t, dv);
            dv[0] *= dtl; dv[1] *= dtl; dv[2] *= dtl;
        }
        ash__point_update(s, a, b, i, dv, due, ends, dtf);
    }
    s->stats.spring_evals += evals;
}

static void ash__pin_bodies_prepare(ash_sheet *s, double t, double dtf);
static void ash__pin_body_target(const ash_sheet *s, const ash__clamp *cl, double p[3]);

/* Where clamp or pin c is at t + dtf: on its body, on its path, or at its anchor. */
static void ash__clamp_target(ash_sheet *s, int c, double t, double dtf, double p[3])
{
    const ash__clamp *cl = &s->clamps[c];
    if (cl->body >= 0) {
        ash__pin_body_target(s, cl, p);
    } else if (cl->path) {
        cl->path(cl->user, t + dtf, p);
        ash__note_garbage(s, p, 3, "the path of clamp or pin %d returned (%g, %g, %g) m at t = %g s", c, p[0], p[1], p[2], t + dtf);
    } else {
        p[0] = cl->anchor[0]; p[1] = cl->anchor[1]; p[2] = cl->anchor[2];
    }
}

/* Clamped masses take their target's position at the end of the sub-step and the velocity
   that gets them there. */
static void ash__advance_clamps(ash_sheet *s, double t, double dtf)
{
    ash__grid *g = &s->g;
    const ash__buf *a = &g->buf[s->cur];
    ash__buf *b = &g->buf[s->cur ^ 1];
    int c;
    ash__pin_bodies_prepare(s, t, dtf);
    for (c = 0; c < s->nclamps; c++) {
        size_t i = ash__clamp_idx(g, &s->clamps[c]);
        double p[3];
        ash__clamp_target(s, c, t, dtf, p);
        b->x[i] = p[0]; b->y[i] = p[1]; b->z[i] = p[2];
        b->vx[i] = (p[0] - a->x[i]) / dtf;
        b->vy[i] = (p[1] - a->y[i]) / dtf;
        b->vz[i] = (p[2] - a->z[i]) / dtf;
        ash__pending_clear(b, i);
    }
}

/* >>refine ----------------------------------------------------------------------------- */

/* The crease measure of THE MODEL (Section 3.1): at a mass, each pair of opposite springs
   (d, d + 1 for d = 0, 2, 4, 6) deviates from a straight line by the angle between one arm and
   the other arm reversed. The arms of pair d at idx on the level-lev lattice: the vectors from
   the point to its two neighbours; 0 if either is outside the sheet (the pair is skipped). */
static inline int ash__pair_arms(const ash_sheet *s, const ash__buf *b, size_t idx, int lev, int d,
                                 double a[3], double c[3])
{
    double q0[6], q1[6];
    if (!ash__neighbour(s, b, idx, lev, d, q0) || !ash__neighbour(s, b, idx, lev, d + 1, q1))
        return 0;
    a[0] = q0[0] - b->x[idx]; a[1] = q0[1] - b->y[idx]; a[2] = q0[2] - b->z[idx];
    c[0] = q1[0] - b->x[idx]; c[1] = q1[1] - b->y[idx]; c[2] = q1[2] - b->z[idx];
    return 1;
}

/* Split condition: does a pair at idx deviate by more than the angle whose cosine is ct (the
   level's split tolerance, or the flat one when coarsening)? cos(deviation) = -a.c / (|a||c|),
   compared without acos. */
static int ash__bent_beyond(const ash_sheet *s, const ash__buf *b, size_t idx, int lev, double ct)
{
    int d;
    if (ct < -1.0) return 0;
    for (d = 0; d < ASH__DIRS; d += 2) {
        double a[3], c[3], dot, nn;
        if (!ash__pair_arms(s, b, idx, lev, d, a, c)) continue;
        dot = -ash__dot(a, c);
        nn = sqrt(ash__dot(a, a) * ash__dot(c, c));
        if (dot < ct * nn) return 1;
    }
    return 0;
}
static int ash__creased(const ash_sheet *s, const ash__buf *b, size_t idx, int lev)
{
    return ash__bent_beyond(s, b, idx, lev, s->cos_tol[lev]);
}

/* The deviation angle (degrees) of the most creased pair at idx, as atan2(|a x c|, -a.c):
   accurate near 0 and 180 degrees, where the cosine the split test compares is not. */
static double ash__crease_angle(const ash_sheet *s, const ash__buf *b, size_t idx, int lev)
{
    double worst = 0.0;
    int d;
    for (d = 0; d < ASH__DIRS; d += 2) {
        double a[3], c[3], cr[3], dot, ang;
        int m;
        if (!ash__pair_arms(s, b, idx, lev, d, a, c)) continue;
        ash__cross(a, c, cr);
        dot = 0;
        for (m = 0; m < 3; m++) dot -= a[m] * c[m];
        ang = atan2(sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]), dot) * 180.0 / ASH__PI;
        if (ang > worst) worst = ang;
    }
    return worst;
}

/* Records a node's level before its first change in this call: each node at most once, so the
   log never outgrows the grid. */
static void ash__log_undo(ash_sheet *s, int i, int j, uint8_t old_level)
{
    ash__undo *u;
    size_t idx = ash__idx(&s->g, i, j);
    if (s->g.flags[idx] & ASH__FLAG_LOGGED) return;
    s->g.flags[idx] |= ASH__FLAG_LOGGED;
    ASH_ASSERT(s->undo_n < s->g.undo_cap);
    u = &s->g.undo[s->undo_n++];
    u->i = i; u->j = j; u->room = (uint8_t)s->g.room; u->old_level = old_level;
}

/* Ends a call's undo log: the logged flags are cleared for the next call. */
static void ash__clear_undo(ash_sheet *s)
{
    size_t k;
    for (k = 0; k < s->undo_n; k++) {
        const ash__undo *u = &s->g.undo[k];
        int sh = s->g.room - u->room;
        s->g.flags[ash__idx(&s->g, u->i << sh, u->j << sh)] &= (uint8_t)~ASH__FLAG_LOGGED;
    }
    s->undo_n = 0;
}

/* Points where a refinement's cost is recorded for the caller's re-run set. */
typedef struct ash__batch {
    int ncand, nrerun; /* candidates live in g.work, the re-run set in g.work2 */
    int refined;       /* refinements the batch made (0: the budget deferred every candidate) */
} ash__batch;

static void ash__add_rerun(ash_sheet *s, ash__batch *bt, size_t idx)
{
    if (s->g.mark[idx]) return;
    s->g.mark[idx] = 1;
    s->g.work2[bt->nrerun++] = (int32_t)idx;
}

static void ash__mass_of_new_point(ash_sheet *s, size_t idx)
{
    s->g.touched[idx] = 0; /* a point born in this step has touched nothing yet */
    /* the paper's rule: every particle has the same mass; the consistent rule re-lumps after */
    s->g.mass[idx] = s->particle_mass;
    s->g.inv_mass[idx] = 1.0 / s->particle_mass;
}

/* Doubles the room of the grid, copying every value bit for bit: (i, j) -> (2i, 2j). The
   candidate and re-run lists of the batch are carried over. */
static ash_result ash__regenerate(ash_sheet *s, ash__batch *bt)
{
    ash__grid ng, *og = &s->g;
    ash__array oa[ASH__GRID_ARRAY_COUNT], na[ASH__GRID_ARRAY_COUNT];
    ash_result r;
    int k;
    memset(&ng, 0, sizeof ng);
    if (og->room >= s->desc.max_level) return ASH_ERR_RANGE;
    r = ash__grid_geometry(s->desc.nx, s->desc.ny, og->room + 1, &ng);
    if (r != ASH_OK) return r;
    r = ash__grid_alloc(&s->al, &ng, og->pending);
    if (r != ASH_OK) return r;
    ash__grid_layout(og, oa);
    ash__grid_layout(&ng, na);
    ash__rebuild_lists(s); /* the batch may have inserted points since the last rebuild */
    for (k = 0; k < s->level_start[ASH_MAX_LEVEL + 1]; k++) {
        size_t o = (size_t)og->active[k], n;
        int i, j;
        ash__ij(og, o, &i, &j);
        n = ash__idx(&ng, 2 * i, 2 * j);
        ash__grid_copy_node(og, oa, &ng, na, o, n);
        ash__tree_insert(&ng, (int32_t)n);
    }
    if (bt) {
        int32_t *lists[2];
        int counts[2], l;
        lists[0] = og->work; lists[1] = og->work2;
        counts[0] = bt->ncand; counts[1] = bt->nrerun;
        for (l = 0; l < 2; l++)
            for (k = 0; k < counts[l]; k++) {
                int i, j;
                size_t n;
                ash__ij(og, (size_t)lists[l][k], &i, &j);
                n = ash__idx(&ng, 2 * i, 2 * j);
                (l ? ng.work2 : ng.work)[k] = (int32_t)n;
                if (l) ng.mark[n] = 1;
            }
    }
    memcpy(ng.undo, og->undo, sizeof(ash__undo) * s->undo_n);
    ash__grid_free(&s->al, og);
    s->g = ng;
    ash__setup_offsets(s);
    ash__rebuild_lists(s);
    s->stats.regenerations++;
    return ASH_OK;
}

/* Refines the mass at *idx (Figure 3): raises it one level and activates the 8 lattice points
   of the new level around it, their state interpolated from the current buffer (the state at
   the start of the sub-step being re-run). Adds the crease point, its active neighbours and the
   new masses to the re-run set. *idx is updated if the grid is regenerated. */
static ash_result ash__refine_node(ash_sheet *s, ash__batch *bt, size_t *idx)
{
    ash__grid *g = &s->g;
    int lev = g->level[*idx], i, j, d, sp;
    ash__buf *cur;
    if (lev >= s->desc.max_level) return ASH_OK;
    if (lev + 1 > g->room) {
        ash__ij(g, *idx, &i, &j);
        {
            ash_result r = ash__regenerate(s, bt);
            if (r != ASH_OK) return r;
        }
        g = &s->g;
        *idx = ash__idx(g, 2 * i, 2 * j);
    }
    ash__ij(g, *idx, &i, &j);
    cur = &g->buf[s->cur];
    ash__add_rerun(s, bt, *idx);
    for (d = 0; d < ASH__DIRS; d++) {
        size_t q = (size_t)((ptrdiff_t)*idx + s->off[lev][d]);
        if (ash__active(g, q)) ash__add_rerun(s, bt, q);
    }
    sp = 1 << (g->room - lev - 1);
    for (d = 0; d < ASH__DIRS; d++) {
        int qi = i + ash__dx[d] * sp, qj = j + ash__dy[d] * sp;
        size_t q;
        double st[6];
        if (qi < 0 || qj < 0 || qi >= g->core_w || qj >= g->core_h) continue;
        q = ash__idx(g, qi, qj);
        if (g->level[q] != ASH__INACTIVE) continue;
        ash__state_at(s, cur, qi, qj, st);
        cur->x[q] = st[0]; cur->y[q] = st[1]; cur->z[q] = st[2];
        cur->vx[q] = st[3]; cur->vy[q] = st[4]; cur->vz[q] = st[5];
        ash__pending_clear(cur, q);
        ash__log_undo(s, qi, qj, ASH__INACTIVE);
        g->level[q] = (uint8_t)(lev + 1);
        g->mass_old[q] = 0;
        g->wx[q] = g->wy[q] = g->wz[q] = 0; /* its share stays with its parents until the next pass */
        ash__mass_of_new_point(s, q);
        ash__tree_insert(g, (int32_t)q);
        ash__add_rerun(s, bt, q);
    }
    ash__log_undo(s, i, j, (uint8_t)lev);
    g->level[*idx] = (uint8_t)(lev + 1);
    s->stats.refinements++;
    return ASH_OK;
}

/* >>mass ------------------------------------------------------------------------------- */

/* Leaf cells of the quadtree over the level-0 cells: a level-l cell is split when its centre
   is an active mass. */
typedef void (*ash__leaf_fn)(ash_sheet *s, void *ctx, int i, int j, int lev);

static void ash__walk_cell(ash_sheet *s, void *ctx, ash__leaf_fn fn, int i, int j, int lev)
{
    const ash__grid *g = &s->g;
    int sp = 1 << (g->room - lev);
    if (lev < g->room && ash__active(g, ash__idx(g, i + sp / 2, j + sp / 2))) {
        int h = sp / 2;
        ash__walk_cell(s, ctx, fn, i, j, lev + 1);
        ash__walk_cell(s, ctx, fn, i + h, j, lev + 1);
        ash__walk_cell(s, ctx, fn, i + h, j + h, lev + 1);
        ash__walk_cell(s, ctx, fn, i, j + h, lev + 1);
        return;
    }
    fn(s, ctx, i, j, lev);
}

static void ash__walk_leaves(ash_sheet *s, void *ctx, ash__leaf_fn fn)
{
    int i, j, sp = 1 << s->g.room;
    for (j = 0; j + sp < s->g.core_h; j += sp)
        for (i = 0; i + sp < s->g.core_w; i += sp) ash__walk_cell(s, ctx, fn, i, j, 0);
}

static void ash__area_put(void *ctx, size_t idx, double w)
{
    ash__grid *g = (ash__grid *)ctx;
    g->area[idx] += w;
}

/* Adds area w to lattice point (i, j), passing a virtual point's share to the masses it is
   interpolated from, so the sum is exactly preserved. */
static void ash__spread(ash_sheet *s, int i, int j, double w)
{
    ash__support(&s->g, i, j, w, ash__area_put, &s->g);
}

/* A leaf gives a quarter of its area to each corner. */
static void ash__lump_leaf(ash_sheet *s, void *ctx, int i, int j, int lev)
{
    double w = s->hx * s->hy * ldexp(1.0, -2 * lev) * 0.25;
    int ci[4], cj[4], k;
    (void)ctx;
    ash__cell_corners(i, j, 1 << (s->g.room - lev), ci, cj);
    for (k = 0; k < 4; k++) ash__spread(s, ci[k], cj[k], w);
}

/* Lumped areas of every active point, and masses under the sheet's rule: the paper's equal
   particles, or density x area. Both rules keep the areas: Section 5 needs the unrefined mass
   of a touching region, density x its area. */
static void ash__compute_masses(ash_sheet *s)
{
    ash__grid *g = &s->g;
    int k, n = s->level_start[ASH_MAX_LEVEL + 1];
    for (k = 0; k < n; k++) g->area[g->active[k]] = 0;
    ash__walk_leaves(s, NULL, ash__lump_leaf);
    for (k = 0; k < n; k++) {
        size_t i = (size_t)g->active[k];
        ASH_ASSERT(g->area[i] > 0);
        g->mass[i] = s->desc.rule == ASH_RULE_PAPER ? s->particle_mass : s->density * g->area[i];
        g->inv_mass[i] = 1.0 / g->mass[i];
    }
}

/* After the consistent rule re-lumps masses, the masses whose mass changed share one velocity
   correction that restores the linear momentum the sheet had before the refinement; an explicit
   mass keeps the impulse it is owed (pending * old mass). */
static void ash__conserve_momentum(ash_sheet *s)
{
    ash__grid *g = &s->g;
    ash__buf *b = &g->buf[s->cur];
    long double dp[3] = {0, 0, 0}, msum = 0;
    int k, n = s->level_start[ASH_MAX_LEVEL + 1];
    for (k = 0; k < n; k++) {
        size_t i = (size_t)g->active[k];
        long double dm = (long double)g->mass_old[i] - (long double)g->mass[i];
        if (g->mass_old[i] == g->mass[i]) continue;
        dp[0] += dm * b->vx[i]; dp[1] += dm * b->vy[i]; dp[2] += dm * b->vz[i];
        if (!(g->flags[i] & ASH__FLAG_CLAMPED)) msum += g->mass[i];
        if (g->mass_old[i] > 0) ash__pending_scale(b, i, g->mass_old[i] / g->mass[i]);
    }
    if (msum <= 0) return;
    for (k = 0; k < n; k++) {
        size_t i = (size_t)g->active[k];
        if (g->mass_old[i] == g->mass[i] || (g->flags[i] & ASH__FLAG_CLAMPED)) continue;
        b->vx[i] += (ash_real)(dp[0] / msum);
        b->vy[i] += (ash_real)(dp[1] / msum);
        b->vz[i] += (ash_real)(dp[2] / msum);
    }
}

static void ash__save_masses(ash_sheet *s)
{
    ash__grid *g = &s->g;
    int k, n = s->level_start[ASH_MAX_LEVEL + 1];
    for (k = 0; k < n; k++) g->mass_old[g->active[k]] = g->mass[g->active[k]];
}

/* >>springs (consistent rule) ---------------------------------------------------------- */

/* Under the consistent rule the springs come from the leaf cells of the adaptive mesh: each
   leaf has its two diagonals, and its edges are cut at every corner of a neighbouring leaf, so
   each piece of the sheet is spanned once. An end that is not a mass is a virtual point; its
   share of the spring's force goes to the masses it is interpolated from (the same weights as
   its position). Every spring therefore acts equally and oppositely on the masses it joins:
   forces are the gradient of one elastic energy, and momentum and energy behave as on a uniform
   grid. All masses move at the finest sub-step (a single rate): the paper's multirate stepping
   exists to give its equal particles the time response of lighter ones, which consistent masses
   already have. A level-m piece (length h / 2^m) has stiffness k and dashpot c / 2^m. */

static void ash__spring_emit(ash_sheet *s, int ai, int aj, int bi, int bj, int diag)
{
    ash__grid *g = &s->g;
    int len = diag ? (bi - ai > 0 ? bi - ai : ai - bi) : (bi - ai) + (bj - aj), m = g->room;
    ash__spring *sp = &g->springs[g->nsprings++];
    double dx = (bi - ai) * ldexp(1.0, -g->room) * s->hx, dy = (bj - aj) * ldexp(1.0, -g->room) * s->hy;
    while (len > 1) { len >>= 1; m--; }
    sp->a = (int32_t)ash__idx(g, ai, aj);
    sp->b = (int32_t)ash__idx(g, bi, bj);
    sp->level = (uint8_t)m;
    sp->diag = (uint8_t)diag;
    sp->rest = sqrt(dx * dx + dy * dy);
    sp->damping = s->desc.damping * ldexp(1.0, -m);
}

/* One straight edge from (i, j) along (di, dj) for n units, cut at every marked corner. */
static void ash__spring_edge(ash_sheet *s, int i, int j, int di, int dj, int n)
{
    int t, pi = i, pj = j;
    for (t = 1; t <= n; t++) {
        int qi = i + di * t, qj = j + dj * t;
        if (t < n && !s->g.mark[ash__idx(&s->g, qi, qj)]) continue;
        ash__spring_emit(s, pi, pj, qi, qj, 0);
        pi = qi; pj = qj;
    }
}

/* Sets the marks of a leaf's corners to *(const uint8_t *)ctx. */
static void ash__mark_corners(ash_sheet *s, void *ctx, int i, int j, int lev)
{
    int ci[4], cj[4], k;
    ash__cell_corners(i, j, 1 << (s->g.room - lev), ci, cj);
    for (k = 0; k < 4; k++) s->g.mark[ash__idx(&s->g, ci[k], cj[k])] = *(const uint8_t *)ctx;
}

/* A leaf emits its diagonals, its bottom and left edges, and its top and right edges only on the
   sheet's outline: every interior edge is shared with a neighbour that emits it. */
static void ash__spring_leaf(ash_sheet *s, void *ctx, int i, int j, int lev)
{
    int sp = 1 << (s->g.room - lev);
    (void)ctx;
    ash__spring_emit(s, i, j, i + sp, j + sp, 1);
    ash__spring_emit(s, i + sp, j, i, j + sp, 1);
    ash__spring_edge(s, i, j, 1, 0, sp);
    ash__spring_edge(s, i, j, 0, 1, sp);
    if (j + sp == s->g.core_h - 1) ash__spring_edge(s, i, j + sp, 1, 0, sp);
    if (i + sp == s->g.core_w - 1) ash__spring_edge(s, i + sp, j, 0, 1, sp);
}

static void ash__ensure_springs(ash_sheet *s)
{
    uint8_t on = 1, off = 0;
    if (s->g.springs_valid) return;
    s->g.nsprings = 0;
    ash__walk_leaves(s, &on, ash__mark_corners);
    ash__walk_leaves(s, NULL, ash__spring_leaf);
    ash__walk_leaves(s, &off, ash__mark_corners);
    s->g.springs_valid = 1;
}

/* Adds force f to lattice point q in the force rows X, Y, Z: to the mass itself, or spread
   over the masses it is interpolated from. */
static void ash__scatter(ash_sheet *s, size_t q, const double f[3], ash_real *X, ash_real *Y, ash_real *Z)
{
    ash__mix mx;
    int k;
    if (ash__active(&s->g, q)) { X[q] += f[0]; Y[q] += f[1]; Z[q] += f[2]; return; }
    ash__mix_of(s, q, &mx);
    for (k = 0; k < mx.n; k++) {
        X[mx.idx[k]] += mx.w[k] * f[0];
        Y[mx.idx[k]] += mx.w[k] * f[1];
        Z[mx.idx[k]] += mx.w[k] * f[2];
    }
}

static void ash__spring_scatter(ash_sheet *s, size_t q, const double f[3])
{
    ash__scatter(s, q, f, s->g.fx, s->g.fy, s->g.fz);
}

static void ash__spring_state(const ash_sheet *s, const ash__buf *b, size_t q, double out[6])
{
    int i, j;
    if (ash__active(&s->g, q)) {
        out[0] = b->x[q]; out[1] = b->y[q]; out[2] = b->z[q];
        out[3] = b->vx[q]; out[4] = b->vy[q]; out[5] = b->vz[q];
        return;
    }
    ash__ij(&s->g, q, &i, &j);
    ash__state_at(s, b, i, j, out);
}

/* >>wind -------------------------------------------------------------------------------
   Aerodynamics on the adaptive surface (THE MODEL, Wind). Each leaf cell is two triangles, cut
   along either diagonal (corners masses or virtual points); a triangle of area A, unit normal
   n and mean velocity v in wind w (at the cell's centre) feels, with u = w - v,
       F = rho A / 2 ( C_d |u| (u.n) n  +  C_l (u.n) (|u| n - (u.n) u / |u|) ):
   pressure drag along the normal (a plate across the flow: rho C_d A |u|^2 / 2; along it:
   nothing), and lift across the flow in the plane of u and n (largest at 45 degrees). In still
   air (w = 0) the drag term takes energy (F.v = -rho C_d A |v| (v.n)^2 / 2) and the lift term
   none. A third of F goes to each of the triangle's corners and the cell takes the mean of its
   two cuts, so each corner of a flat cell gets a quarter, as it gets a quarter of the cell's
   area as mass (>>mass): a flat sheet of the consistent rule falls flat, whatever its
   refinement. A virtual corner passes its share to the masses it is interpolated from, so the
   total is that of the triangles: area, not mass, carries it, under either rule. The pass runs at the start of every level-0 sub-step
   (every implicit step) from that instant's state and the masses hold their share until the
   next; a mass created meanwhile starts with none (its parents carry its share). */

/* The force on one triangle with corner states p0, p1, p2 (position, velocity) in wind w. */
static void ash__triangle_wind(const ash_sheet *s, const double *p0, const double *p1, const double *p2, const double w[3], double f[3])
{
    const ash_desc *d = &s->desc;
    double e1[3], e2[3], n[3], u[3], area2, un, umag, q;
    int k;
    f[0] = f[1] = f[2] = 0;
    for (k = 0; k < 3; k++) {
        e1[k] = p1[k] - p0[k];
        e2[k] = p2[k] - p0[k];
    }
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    area2 = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(area2 > 0)) return; /* a collapsed triangle meets no air */
    for (k = 0; k < 3; k++) {
        n[k] /= area2;
        u[k] = w[k] - (p0[3 + k] + p1[3 + k] + p2[3 + k]) / 3.0;
    }
    umag = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    if (!(umag > 0)) return;
    un = u[0] * n[0] + u[1] * n[1] + u[2] * n[2];
    q = 0.25 * d->air_density * area2; /* rho A / 2 */
    for (k = 0; k < 3; k++)
        f[k] = q * (d->wind_drag * umag * un * n[k] + d->wind_lift * un * (umag * n[k] - un * u[k] / umag));
}

typedef struct ash__wind_ctx { const ash__buf *b; double t; } ash__wind_ctx;

static void ash__wind_leaf(ash_sheet *s, void *ctx, int i, int j, int lev)
{
    /* corners 0 1 2 3 counter-clockwise from (i, j); the cuts 0-2 and 1-3, two triangles each */
    static const int tri[4][3] = {{0, 1, 2}, {0, 2, 3}, {0, 1, 3}, {1, 2, 3}};
    const ash__wind_ctx *wc = (const ash__wind_ctx *)ctx;
    const ash_desc *d = &s->desc;
    const ash__grid *g = &s->g;
    int sp = 1 << (g->room - lev), k, m;
    size_t q[4];
    double st[4][6], fc[4][3] = {{0}}, w[3];
    q[0] = ash__idx(g, i, j);
    q[1] = ash__idx(g, i + sp, j);
    q[2] = ash__idx(g, i + sp, j + sp);
    q[3] = ash__idx(g, i, j + sp);
    for (k = 0; k < 4; k++) ash__spring_state(s, wc->b, q[k], st[k]);
    if (d->wind_fn) {
        double c[3];
        for (m = 0; m < 3; m++) c[m] = 0.25 * (st[0][m] + st[1][m] + st[2][m] + st[3][m]);
        d->wind_fn(d->wind_user, wc->t, c, w);
        ash__note_garbage(s, w, 3, "desc.wind_fn returned (%g, %g, %g) m/s at (%g, %g, %g) m, t = %g s", w[0], w[1], w[2], c[0], c[1], c[2], wc->t);
        if (!(ash__finite(w[0]) && ash__finite(w[1]) && ash__finite(w[2]))) return; /* the step is refused */
    } else {
        for (m = 0; m < 3; m++) w[m] = d->wind[m];
    }
    for (k = 0; k < 4; k++) {
        double f[3];
        ash__triangle_wind(s, st[tri[k][0]], st[tri[k][1]], st[tri[k][2]], w, f);
        for (m = 0; m < 3; m++) { /* a third to each corner, half for the mean of the two cuts */
            fc[tri[k][0]][m] += f[m] / 6.0;
            fc[tri[k][1]][m] += f[m] / 6.0;
            fc[tri[k][2]][m] += f[m] / 6.0;
        }
    }
    for (k = 0; k < 4; k++) ash__scatter(s, q[k], fc[k], s->g.wx, s->g.wy, s->g.wz);
}

/* The wind's share of every mass from the state in b at time t. */
static void ash__wind_pass(ash_sheet *s, const ash__buf *b, double t)
{
    ash__wind_ctx wc;
    int k;
    for (k = 0; k < s->level_start[ASH_MAX_LEVEL + 1]; k++) {
        size_t i = (size_t)s->g.active[k];
        s->g.wx[i] = s->g.wy[i] = s->g.wz[i] = 0;
    }
    wc.b = b;
    wc.t = t;
    ash__walk_leaves(s, &wc, ash__wind_leaf);
}

/* Force of one spring on its end a (end b receives the opposite); returns its elastic energy. */
static double ash__spring_force(const ash_sheet *s, const ash__buf *b, const ash__spring *sp, double f[3])
{
    double pa[6], pb[6], d[3], len, ext, rate, mag, L = sp->rest;
    double k = s->desc.stiffness, c = sp->damping;
    int m;
    ash__spring_state(s, b, (size_t)sp->a, pa);
    ash__spring_state(s, b, (size_t)sp->b, pb);
    for (m = 0; m < 3; m++) d[m] = pb[m] - pa[m];
    len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    f[0] = f[1] = f[2] = 0;
    ext = len - L;
    if (!(len > 0)) return 0.5 * k * ext * ext; /* coincident ends: no direction, no force */
    for (m = 0; m < 3; m++) d[m] /= len;
    rate = (pb[3] - pa[3]) * d[0] + (pb[4] - pa[4]) * d[1] + (pb[5] - pa[5]) * d[2];
    mag = k * ext + c * rate;
    for (m = 0; m < 3; m++) f[m] = mag * d[m];
    return 0.5 * k * ext * ext;
}

/* ash__spring_force for a spring whose ends are both masses, without the energy: the same
   operations in the same order, so the same bits. */
static void ash__spring_force_direct(const ash__buf *ASH__RESTRICT b, const ash__spring *sp,
                                     double k, double *ASH__RESTRICT f)
{
    size_t a = (size_t)sp->a, q = (size_t)sp->b;
    double d0 = (double)b->x[q] - (double)b->x[a], d1 = (double)b->y[q] - (double)b->y[a];
    double d2 = (double)b->z[q] - (double)b->z[a];
    double len = sqrt(d0 * d0 + d1 * d1 + d2 * d2), ext = len - sp->rest, rate, mag;
    if (!(len > 0)) { f[0] = f[1] = f[2] = 0; return; }
    d0 /= len; d1 /= len; d2 /= len;
    rate = ((double)b->vx[q] - (double)b->vx[a]) * d0 + ((double)b->vy[q] - (double)b->vy[a]) * d1 +
           ((double)b->vz[q] - (double)b->vz[a]) * d2;
    mag = k * ext + sp->damping * rate;
    f[0] = mag * d0; f[1] = mag * d1; f[2] = mag * d2;
}

/* The fast path: every spring's force first (into kscratch, 3 per spring), then the scatter in
   spring order, so each mass's sum takes its terms in the order of the general loop. The force
   pass has no stores into the sums it would wait on, and reads masses directly. */
static void ash__spring_forces_fast(ash_sheet *s, const ash__buf *b)
{
    ash__grid *g = &s->g;
    double *f = g->kscratch;
    ash_real *fx = g->fx, *fy = g->fy, *fz = g->fz;
    int k;
    for (k = 0; k < g->nsprings; k++) {
        const ash__spring *sp = &g->springs[k];
        if (ash__active(g, (size_t)sp->a) && ash__active(g, (size_t)sp->b))
            ash__spring_force_direct(b, sp, s->desc.stiffness, f + 3 * k);
        else
            ash__spring_force(s, b, sp, f + 3 * k);
    }
    for (k = 0; k < g->nsprings; k++) { /* ash__spring_scatter with its common case inline */
        const ash__spring *sp = &g->springs[k];
        size_t a = (size_t)sp->a, q = (size_t)sp->b;
        const double *fk = f + 3 * k;
        double r[3];
        if (ash__active(g, a)) { fx[a] += fk[0]; fy[a] += fk[1]; fz[a] += fk[2]; }
        else ash__spring_scatter(s, a, fk);
        r[0] = -fk[0]; r[1] = -fk[1]; r[2] = -fk[2];
        if (ash__active(g, q)) { fx[q] += r[0]; fy[q] += r[1]; fz[q] += r[2]; }
        else ash__spring_scatter(s, q, r);
    }
}

static void ash__bend_forces_add(ash_sheet *s, const ash__buf *b);

/* Spring and bending forces of the whole sheet from buffer b into g->fx/fy/fz of the active
   masses. */
static void ash__spring_forces(ash_sheet *s, const ash__buf *b)
{
    ash__grid *g = &s->g;
    int k, n = s->level_start[ASH_MAX_LEVEL + 1];
    ash__ensure_springs(s);
    for (k = 0; k < n; k++) { size_t i = (size_t)g->active[k]; g->fx[i] = g->fy[i] = g->fz[i] = 0; }
    if (!s->general_kernels) ash__spring_forces_fast(s, b);
    else
        for (k = 0; k < g->nsprings; k++) {
            double f[3], r[3];
            ash__spring_force(s, b, &g->springs[k], f);
            ash__spring_scatter(s, (size_t)g->springs[k].a, f);
            r[0] = -f[0]; r[1] = -f[1]; r[2] = -f[2];
            ash__spring_scatter(s, (size_t)g->springs[k].b, r);
        }
    s->stats.spring_evals += g->nsprings;
    if (s->bend) ash__bend_forces_add(s, b);
}

/* Adds the forces on mass i that act on it alone (gravity, drag, the external force) at time t. */
static inline void ash__node_force(const ash_sheet *s, const ash__buf *b, size_t i, double t, double f[3])
{
    double m = s->g.mass[i], v[3];
    int q;
    v[0] = b->vx[i]; v[1] = b->vy[i]; v[2] = b->vz[i];
    for (q = 0; q < 3; q++) f[q] += m * (s->desc.gravity[q] - s->desc.drag * v[q]);
    if (s->wind) { f[0] += s->g.wx[i]; f[1] += s->g.wy[i]; f[2] += s->g.wz[i]; }
    if (s->desc.force) ash__external_force(s, b, i, m, t, f);
}

/* The force on mass i under the consistent rule: its scattered spring forces (gathered by
   ash__spring_forces from buffer b) with gravity, drag and the external force at time t. */
static inline void ash__consistent_force(const ash_sheet *s, const ash__buf *b, size_t i, double t, double f[3])
{
    const ash__grid *g = &s->g;
    f[0] = g->fx[i]; f[1] = g->fy[i]; f[2] = g->fz[i];
    ash__node_force(s, b, i, t, f);
}

/* One single-rate sub-step of every active mass under the consistent rule. */
static void ash__advance_consistent(ash_sheet *s, double t, double dtf)
{
    ash__grid *g = &s->g;
    const ash__buf *a = &g->buf[s->cur];
    ash__buf *b = &g->buf[s->cur ^ 1];
    int k, n = s->level_start[ASH_MAX_LEVEL + 1];
    ash__spring_forces(s, a);
    for (k = 0; k < n; k++) {
        size_t i = (size_t)g->active[k];
        double im = g->inv_mass[i], f[3], dv[3];
        int q;
        if (g->flags[i] & ASH__FLAG_CLAMPED) continue;
        ash__consistent_force(s, a, i, t, f);
        for (q = 0; q < 3; q++) dv[q] = f[q] * im * dtf;
        ash__point_update(s, a, b, i, dv, 1, 1, dtf);
    }
}

/* Elastic energy of the consistent rule's springs. */
static double ash__spring_energy(ash_sheet *s)
{
    long double e = 0;
    int k;
    ash__ensure_springs(s);
    for (k = 0; k < s->g.nsprings; k++) {
        double f[3];
        e += ash__spring_force(s, &s->g.buf[s->cur], &s->g.springs[k], f);
    }
    return (double)e;
}

/* >>bending ---------------------------------------------------------------------------- */

/* Bending (desc.bending = B, N m per unit width). The energy is that of a plate with no
   Poisson effect, written on the sheet's material coordinates:
       E = B/2 * integral of ( |x_uu|^2 + 2 |x_uv|^2 + |x_vv|^2 ) dA,
   which for a cloth that does not stretch is B/2 (k1^2 + k2^2) per area: the same for a fold in
   any direction (so the lattice has no preferred fold), zero for any rigid motion, and exactly
   quadratic in the positions (Bergou et al. 2006 make the same observation for the isometric
   bending of a triangle mesh). Discretised at every mass p of level l on its own lattice
   (spacing h / 2^l):
       x_uu ~ (x_E - 2 x_p + x_W) / hu^2,  x_vv alike,  x_uv ~ (x_NE - x_SE - x_NW + x_SW) / (4 hu hv),
   each weighted by p's lumped area A_p (the consistent rule's areas, which tile the sheet
   exactly). On the sheet's edge a difference that would reach outside is taken at the next
   lattice point inward (second differences are exact for quadratics, so a uniform curvature
   is measured right up to the edge). A stencil point that is not a mass is read through a
   cubic prolongation from the coarser lattice it lies on (the 4-point rule -1 9 9 -1 / 16
   along each axis it is a midpoint of, 3 6 -1 / 8 next to the sheet's edge): the linear
   interpolation of the hanging-node rule puts such a point on the chord of a curved coarse
   cell, which would count the chord's kink as bending (+3 to +21 % energy on randomly
   refined cylinders, measured in development); the cubic rule reads a uniform curvature
   exactly to second order at every border, so the energy is resolution-consistent: a sheet
   bent to curvature k stores
   B k^2 A / 2 at every level and under any refinement, to the discretisation error of its
   coarsest level (about -(k h)^2 / 6).
   Why this discretisation: it is one energy on the adaptive mesh whose stencils expand into
   the masses only (virtual points pass their share on), so the forces are its exact gradient;
   it is quadratic, so the force is linear in the positions, its Jacobian is constant between
   refinements (implicit Euler takes it exactly), and it is stored once per refinement as
   pair coefficients: E = 1/4 sum_ij q_ij |x_j - x_i|^2, f_i = sum_j q_ij (x_j - x_i). Each pair
   acts along the line between its two masses, equal and opposite, so linear and angular
   momentum are kept to round-off, and a translation changes only the rounding. It costs about
   12 pairs per mass on a uniform lattice (20 near borders). Dihedral-angle bending (discrete
   shells) would be nonlinear, need the leaf triangles, and depend on their orientation.
   Limits: the energy counts in-plane second derivatives too, so a strongly non-uniform
   stretch costs a little bending energy (cloth stretches by a few per cent); bending has no
   dashpot (the springs' dashpots and drag damp it). */

typedef struct ash__bend_ent { int32_t idx; double w; } ash__bend_ent;
typedef struct ash__bend_pair { int32_t row, col; double q; } ash__bend_pair;
typedef struct ash__bend_coef { int32_t col; uint8_t level; double q; } ash__bend_coef;

/* The pair coefficients of the current active set: row r (the r-th active point) holds
   coef[row_start[r] .. row_start[r + 1]), columns as grid indices in increasing order. Buffers
   only grow, so rebuilding an active set that was built before never allocates (the rollback
   relies on it). */
typedef struct ash__bending {
    int rows;
    int32_t *row_start;
    ash__bend_coef *coef;
    ash__bend_pair *pairs, *sorted; /* assembly: in term order, then stably sorted by row */
    ash__bend_ent *ent;             /* assembly: one stencil expanded into masses */
    size_t cap_rows, cap_coef, cap_pairs, cap_sorted, cap_ent, npairs, nent;
} ash__bending;

/* Grows a buffer of elements of `size` bytes to hold at least `need`, keeping its first `keep`
   elements. NOMEM leaves it as it was. */
static ash_result ash__grow(const ash_allocator *al, void **buf, size_t *cap, size_t need, size_t size,
                            size_t keep)
{
    size_t ncap = *cap ? *cap : 64;
    void *nb;
    if (need <= *cap) return ASH_OK;
    while (ncap < need) {
        if (ncap > ((size_t)-1) / 2 / size) return ASH_ERR_NOMEM;
        ncap *= 2;
    }
    nb = ash__alloc(al, ncap * size);
    if (!nb) return ASH_ERR_NOMEM;
    if (keep) memcpy(nb, *buf, keep * size);
    ash__free(al, *buf, *cap * size);
    *buf = nb;
    *cap = ncap;
    return ASH_OK;
}

/* Weights of the cubic prolongation along one axis for a point midway between the lattice
   points at c - sp and c + sp: the 4-point rule where c - 3 sp and c + 3 sp are on the sheet,
   the one-sided 3-point rule (exact for quadratics) where one of them is not, else linear. */
static int ash__bend_rule(int c, int sp, int last, int off[4], double w[4])
{
    int lo = c - 3 * sp >= 0, hi = c + 3 * sp <= last;
    if (lo && hi) {
        off[0] = -3 * sp; off[1] = -sp; off[2] = sp; off[3] = 3 * sp;
        w[0] = -1.0 / 16.0; w[1] = 9.0 / 16.0; w[2] = 9.0 / 16.0; w[3] = -1.0 / 16.0;
        return 4;
    }
    if (lo || hi) {
        int d = hi ? 1 : -1;
        off[0] = -d * sp; off[1] = d * sp; off[2] = 3 * d * sp;
        w[0] = 3.0 / 8.0; w[1] = 6.0 / 8.0; w[2] = -1.0 / 8.0;
        return 3;
    }
    off[0] = -sp; off[1] = sp; w[0] = w[1] = 0.5;
    return 2;
}

/* Adds w x(mass idx) to the stencil being expanded, merging repeats. */
static ash_result ash__bend_add(ash_sheet *s, ash__bending *bd, int32_t idx, double w)
{
    size_t k;
    for (k = 0; k < bd->nent; k++)
        if (bd->ent[k].idx == idx) { bd->ent[k].w += w; return ASH_OK; }
    if (ash__grow(&s->al, (void **)&bd->ent, &bd->cap_ent, bd->nent + 1, sizeof *bd->ent, bd->nent) != ASH_OK)
        return ASH_ERR_NOMEM;
    bd->ent[bd->nent].idx = idx;
    bd->ent[bd->nent++].w = w;
    return ASH_OK;
}

/* Expands w x(lattice point i, j) into masses: the point itself, or its cubic prolongation
   from the coarser lattice it is born on, recursively (level 0 is always active). */
static ash_result ash__bend_expand(ash_sheet *s, ash__bending *bd, int i, int j, double w)
{
    const ash__grid *g = &s->g;
    int t, tj, sp, a, b, ni = 1, nj = 1, oi[4] = {0, 0, 0, 0}, oj[4] = {0, 0, 0, 0};
    double wi[4] = {1, 0, 0, 0}, wj[4] = {1, 0, 0, 0};
    size_t idx = ash__idx(g, i, j);
    if (ash__active(g, idx)) return ash__bend_add(s, bd, (int32_t)idx, w);
    t = ash__ctz(i, g->room);
    tj = ash__ctz(j, g->room);
    if (tj < t) t = tj;
    sp = 1 << t;
    if ((i >> t) & 1) ni = ash__bend_rule(i, sp, g->core_w - 1, oi, wi);
    if ((j >> t) & 1) nj = ash__bend_rule(j, sp, g->core_h - 1, oj, wj);
    for (b = 0; b < nj; b++)
        for (a = 0; a < ni; a++) {
            ash_result r = ash__bend_expand(s, bd, i + oi[a], j + oj[b], w * wi[a] * wj[b]);
            if (r != ASH_OK) return r;
        }
    return ASH_OK;
}

/* One difference stencil (np lattice points, coefficients c) of weight wt = B A W: its energy
   wt |D x|^2 / 2 gives q = -wt c_a c_b to every ordered pair of distinct masses in it. */
static ash_result ash__bend_term(ash_sheet *s, ash__bending *bd, const int32_t *row_of, const int (*pt)[2],
                                 const double *c, int np, double wt)
{
    size_t a, b;
    int k;
    ash_result r = ASH_OK;
    bd->nent = 0;
    for (k = 0; k < np && r == ASH_OK; k++) r = ash__bend_expand(s, bd, pt[k][0], pt[k][1], c[k]);
    if (r == ASH_OK)
        r = ash__grow(&s->al, (void **)&bd->pairs, &bd->cap_pairs, bd->npairs + bd->nent * bd->nent,
                      sizeof *bd->pairs, bd->npairs);
    if (r != ASH_OK) return r;
    for (a = 0; a < bd->nent; a++)
        for (b = 0; b < bd->nent; b++) {
            ash__bend_pair *p;
            if (a == b) continue;
            p = &bd->pairs[bd->npairs++];
            p->row = row_of[bd->ent[a].idx];
            p->col = bd->ent[b].idx;
            p->q = -(bd->ent[a].w * bd->ent[b].w) * wt; /* the product commutes: q_ab == q_ba */
        }
    return ASH_OK;
}

/* Centre of a second difference of spacing sp at lattice coordinate c (0..last): c itself, or
   the next lattice point inward at the sheet's edge; -1 when the sheet is too narrow. */
static int ash__bend_centre(int c, int sp, int last)
{
    if (c - sp < 0) c += sp;
    else if (c + sp > last) c -= sp;
    return c - sp >= 0 && c + sp <= last ? c : -1;
}

/* The three difference stencils of the mass at idx, on its level's lattice. */
static ash_result ash__bend_mass_terms(ash_sheet *s, ash__bending *bd, const int32_t *row_of, size_t idx)
{
    const ash__grid *g = &s->g;
    int i, j, lev = g->level[idx], sp = 1 << (g->room - lev), ci, cj;
    double hu = s->hx * ldexp(1.0, -lev), hv = s->hy * ldexp(1.0, -lev);
    double wt = s->desc.bending * (double)g->area[idx];
    ash_result r = ASH_OK;
    ash__ij(g, idx, &i, &j);
    ci = ash__bend_centre(i, sp, g->core_w - 1);
    cj = ash__bend_centre(j, sp, g->core_h - 1);
    if (ci >= 0) {
        const int pt[3][2] = {{ci - sp, j}, {ci, j}, {ci + sp, j}};
        const double e = 1.0 / (hu * hu), c[3] = {e, -2.0 * e, e};
        r = ash__bend_term(s, bd, row_of, pt, c, 3, wt);
    }
    if (cj >= 0 && r == ASH_OK) {
        const int pt[3][2] = {{i, cj - sp}, {i, cj}, {i, cj + sp}};
        const double e = 1.0 / (hv * hv), c[3] = {e, -2.0 * e, e};
        r = ash__bend_term(s, bd, row_of, pt, c, 3, wt);
    }
    if (ci >= 0 && cj >= 0 && r == ASH_OK) {
        const int pt[4][2] = {{ci + sp, cj + sp}, {ci + sp, cj - sp}, {ci - sp, cj + sp}, {ci - sp, cj - sp}};
        const double e = 1.0 / (4.0 * hu * hv), c[4] = {e, -e, -e, e};
        r = ash__bend_term(s, bd, row_of, pt, c, 4, 2.0 * wt);
    }
    return r;
}

/* Sorts the pairs by row (counting sort) and within a row by column (insertion sort), both
   stable, and sums repeats in term order into the rows: q_ab and q_ba take the same terms in
   the same order, so the stored coefficients are exactly symmetric. */
static ash_result ash__bend_compress(ash_sheet *s, ash__bending *bd, int n)
{
    size_t k, m = 0;
    int r;
    ash_result res = ash__grow(&s->al, (void **)&bd->row_start, &bd->cap_rows, (size_t)n + 1, sizeof(int32_t), 0);
    if (res == ASH_OK) res = ash__grow(&s->al, (void **)&bd->sorted, &bd->cap_sorted, bd->npairs, sizeof *bd->sorted, 0);
    if (res == ASH_OK) res = ash__grow(&s->al, (void **)&bd->coef, &bd->cap_coef, bd->npairs, sizeof *bd->coef, 0);
    if (res != ASH_OK) return res;
    memset(bd->row_start, 0, sizeof(int32_t) * ((size_t)n + 1));
    for (k = 0; k < bd->npairs; k++) bd->row_start[bd->pairs[k].row + 1]++;
    for (r = 0; r < n; r++) bd->row_start[r + 1] += bd->row_start[r];
    for (k = 0; k < bd->npairs; k++) bd->sorted[bd->row_start[bd->pairs[k].row]++] = bd->pairs[k];
    for (r = n; r > 0; r--) bd->row_start[r] = bd->row_start[r - 1]; /* the scatter advanced each start */
    bd->row_start[0] = 0;
    for (r = 0; r < n; r++) {
        size_t a = (size_t)bd->row_start[r], b = (size_t)bd->row_start[r + 1], x, first = m;
        for (x = a + 1; x < b; x++) {
            ash__bend_pair p = bd->sorted[x];
            size_t y = x;
            while (y > a && bd->sorted[y - 1].col > p.col) { bd->sorted[y] = bd->sorted[y - 1]; y--; }
            bd->sorted[y] = p;
        }
        for (x = a; x < b; x++) {
            if (m > first && bd->coef[m - 1].col == bd->sorted[x].col) bd->coef[m - 1].q += bd->sorted[x].q;
            else { bd->coef[m].col = bd->sorted[x].col; bd->coef[m].level = 0; bd->coef[m].q = bd->sorted[x].q; m++; }
        }
        bd->row_start[r] = (int32_t)first;
    }
    bd->row_start[n] = (int32_t)m;
    bd->rows = n;
    return ASH_OK;
}

/* Rebuilds the pair coefficients for the current active points and areas (after every change
   of the active set). row_of: a per-node scratch array, grid index -> row. */
static ash_result ash__bend_build(ash_sheet *s, ash__bending *bd, int32_t *row_of)
{
    const ash__grid *g = &s->g;
    int k, n = s->level_start[ASH_MAX_LEVEL + 1];
    ash_result r = ASH_OK;
    bd->npairs = 0;
    bd->rows = 0;
    if (!(s->desc.bending > 0)) return ASH_OK;
    for (k = 0; k < n; k++) row_of[g->active[k]] = k;
    for (k = 0; k < n && r == ASH_OK; k++) r = ash__bend_mass_terms(s, bd, row_of, (size_t)g->active[k]);
    if (r == ASH_OK) r = ash__bend_compress(s, bd, n);
    if (r != ASH_OK) bd->rows = 0;
    return r;
}

/* Bending force on the r-th active point (at grid index i) from the state b, added to f. */
static void ash__bend_force(const struct ash__bending *bd, const ash__buf *b, int r, size_t i, ash__acc f[3])
{
    const ash__bend_coef *c = bd->coef + bd->row_start[r], *end = bd->coef + bd->row_start[r + 1];
    const double xi = (double)b->x[i], yi = (double)b->y[i], zi = (double)b->z[i];
    for (; c < end; c++) {
        size_t j = (size_t)c->col;
        ASH__ACC_ADD(f[0], c->q * ((double)b->x[j] - xi));
        ASH__ACC_ADD(f[1], c->q * ((double)b->y[j] - yi));
        ASH__ACC_ADD(f[2], c->q * ((double)b->z[j] - zi));
    }
}

/* Adds the bending force of every row to g->fx/fy/fz (the consistent rule's force pass). */
static void ash__bend_forces_add(ash_sheet *s, const ash__buf *b)
{
    ash__grid *g = &s->g;
    int r;
    for (r = 0; r < s->bend->rows; r++) {
        size_t i = (size_t)g->active[r];
        ash__acc f[3];
        ASH__ACC_ZERO(f[0]); ASH__ACC_ZERO(f[1]); ASH__ACC_ZERO(f[2]);
        ash__bend_force(s->bend, b, r, i, f);
        g->fx[i] += ASH__ACC_GET(f[0]);
        g->fy[i] += ASH__ACC_GET(f[1]);
        g->fz[i] += ASH__ACC_GET(f[2]);
    }
}

/* Bending energy of the state b: 1/4 sum over rows and their pairs of q |x_j - x_i|^2. */
static double ash__bend_energy(const ash_sheet *s, const ash__bending *bd, const ash__buf *b)
{
    long double e = 0;
    int r;
    for (r = 0; r < bd->rows; r++) {
        size_t i = (size_t)s->g.active[r];
        int32_t m;
        for (m = bd->row_start[r]; m < bd->row_start[r + 1]; m++) {
            size_t j = (size_t)bd->coef[m].col;
            double dx = (double)b->x[j] - (double)b->x[i], dy = (double)b->y[j] - (double)b->y[i];
            double dz = (double)b->z[j] - (double)b->z[i];
            e += 0.25L * bd->coef[m].q * (dx * dx + dy * dy + dz * dz);
        }
    }
    return (double)e;
}

/* After every change of the active set (and its lumped areas): the pair coefficients of the
   new set. NOMEM leaves the sheet for the caller to roll back. */
static void ash__rates_update(ash_sheet *s);
static ash_result ash__bend_update(ash_sheet *s)
{
    ash_result r = s->bend ? ash__bend_build(s, s->bend, s->g.brow) : ASH_OK;
    if (r == ASH_OK) ash__rates_update(s);
    return r;
}

static void ash__bend_free(const ash_allocator *al, ash__bending *bd)
{
    ash__free(al, bd->row_start, bd->cap_rows * sizeof(int32_t));
    ash__free(al, bd->coef, bd->cap_coef * sizeof *bd->coef);
    ash__free(al, bd->pairs, bd->cap_pairs * sizeof *bd->pairs);
    ash__free(al, bd->sorted, bd->cap_sorted * sizeof *bd->sorted);
    ash__free(al, bd->ent, bd->cap_ent * sizeof *bd->ent);
    memset(bd, 0, sizeof *bd);
}

/* >>multirate
   Asynchronous variational stepping on a regular schedule (Lew, Marsden, Ortiz and West 2003):
   a level-l spring or bending pair fires every level-l sub-step dt_l, giving its masses equal
   and opposite impulses f dt_l computed from their positions at that instant; every mass moves
   on at its current velocity every finest tick. A mass feels gravity, drag and the external
   force at the sub-step of the finest element it is in (its rate). Each impulse is reciprocal,
   so linear momentum is kept; each element's kick-drift pair is a symplectic map, so energy
   stays bounded where every element is within its own level's bound; and a step costs each
   element's own rate, not the finest rate times every spring. */

/* Rates: the finest level of every spring a mass is in (through the hanging-node weights of a
   virtual end), then of every bending pair (a pair fires at the finer of its masses' spring
   rates). */
static void ash__rates_update(ash_sheet *s)
{
    ash__grid *g = &s->g;
    int k, n = s->level_start[ASH_MAX_LEVEL + 1], e;
    if (!ash__multirate(s)) return;
    ash__ensure_springs(s);
    for (k = 0; k < n; k++) g->rate[g->active[k]] = 0;
    for (k = 0; k < g->nsprings; k++) {
        const ash__spring *sp = &g->springs[k];
        for (e = 0; e < 2; e++) {
            size_t q = (size_t)(e ? sp->b : sp->a);
            ash__mix mx;
            int i, j, m;
            if (ash__active(g, q)) { if (g->rate[q] < sp->level) g->rate[q] = sp->level; continue; }
            mx.n = 0;
            ash__ij(g, q, &i, &j);
            ash__mix_add(s, &mx, i, j, 1.0);
            for (m = 0; m < mx.n; m++) if (g->rate[mx.idx[m]] < sp->level) g->rate[mx.idx[m]] = sp->level;
        }
    }
    if (s->bend) {
        ash__bending *bd = s->bend;
        int r;
        int32_t m;
        for (r = 0; r < bd->rows; r++) {
            uint8_t ri = g->rate[g->active[r]];
            for (m = bd->row_start[r]; m < bd->row_start[r + 1]; m++) {
                uint8_t rj = g->rate[bd->coef[m].col];
                bd->coef[m].level = ri > rj ? ri : rj;
            }
        }
        for (r = 0; r < bd->rows; r++)
            for (m = bd->row_start[r]; m < bd->row_start[r + 1]; m++)
                if (g->rate[g->active[r]] < bd->coef[m].level) g->rate[g->active[r]] = bd->coef[m].level;
    }
}

/* Impulses of the springs due at this tick (level >= lmin) into g->fx/fy/fz, with the force
   kernels' common case (both ends masses) inline. */
static int64_t ash__multirate_springs(ash_sheet *s, const ash__buf *b, int lmin)
{
    ash__grid *g = &s->g;
    ash_real *fx = g->fx, *fy = g->fy, *fz = g->fz;
    int k, n = s->level_start[ASH_MAX_LEVEL + 1];
    int64_t evals = 0;
    ash__ensure_springs(s);
    for (k = 0; k < n; k++) { size_t i = (size_t)g->active[k]; fx[i] = fy[i] = fz[i] = 0; }
    for (k = 0; k < g->nsprings; k++) {
        const ash__spring *sp = &g->springs[k];
        size_t a = (size_t)sp->a, q = (size_t)sp->b;
        double f[3], r[3], dt;
        int aa, qa, m;
        if (sp->level < lmin) continue;
        dt = s->dt[sp->level];
        aa = ash__active(g, a);
        qa = ash__active(g, q);
        if (aa && qa) ash__spring_force_direct(b, sp, s->desc.stiffness, f);
        else ash__spring_force(s, b, sp, f);
        for (m = 0; m < 3; m++) { f[m] *= dt; r[m] = -f[m]; }
        if (aa) { fx[a] += f[0]; fy[a] += f[1]; fz[a] += f[2]; } else ash__spring_scatter(s, a, f);
        if (qa) { fx[q] += r[0]; fy[q] += r[1]; fz[q] += r[2]; } else ash__spring_scatter(s, q, r);
        evals++;
    }
    return evals;
}

/* Bending impulse of row r's pairs due at this tick, added to J. */
static void ash__multirate_bend(const ash_sheet *s, const ash__buf *b, int r, size_t i, int lmin, double J[3])
{
    const ash__bending *bd = s->bend;
    int32_t m;
    ash__acc f[3];
    ASH__ACC_ZERO(f[0]); ASH__ACC_ZERO(f[1]); ASH__ACC_ZERO(f[2]);
    for (m = bd->row_start[r]; m < bd->row_start[r + 1]; m++) {
        const ash__bend_coef *c = &bd->coef[m];
        size_t j = (size_t)c->col;
        double qd;
        if (c->level < lmin) continue;
        qd = c->q * s->dt[c->level];
        ASH__ACC_ADD(f[0], qd * ((double)b->x[j] - (double)b->x[i]));
        ASH__ACC_ADD(f[1], qd * ((double)b->y[j] - (double)b->y[i]));
        ASH__ACC_ADD(f[2], qd * ((double)b->z[j] - (double)b->z[i]));
    }
    J[0] += ASH__ACC_GET(f[0]); J[1] += ASH__ACC_GET(f[1]); J[2] += ASH__ACC_GET(f[2]);
}

/* One finest tick under the multirate scheme: the due elements' impulses, then every mass
   kicked and moved on by dtf. */
static void ash__advance_multirate(ash_sheet *s, int lmin, double t, double dtf)
{
    ash__grid *g = &s->g;
    const ash__buf *a = &g->buf[s->cur];
    ash__buf *b = &g->buf[s->cur ^ 1];
    int k, n = s->level_start[ASH_MAX_LEVEL + 1], q;
    s->stats.spring_evals += ash__multirate_springs(s, a, lmin);
    for (k = 0; k < n; k++) {
        size_t i = (size_t)g->active[k];
        double im = g->inv_mass[i], J[3];
        if (g->flags[i] & ASH__FLAG_CLAMPED) continue;
        J[0] = g->fx[i]; J[1] = g->fy[i]; J[2] = g->fz[i];
        if (s->bend) ash__multirate_bend(s, a, k, i, lmin, J);
        if (g->rate[i] >= lmin) {
            double f[3] = {0, 0, 0}, dt = s->dt[g->rate[i]];
            ash__node_force(s, a, i, t, f);
            for (q = 0; q < 3; q++) J[q] += f[q] * dt;
        }
        for (q = 0; q < 3; q++) J[q] *= im;
        ash__point_update(s, a, b, i, J, 1, 1, dtf);
    }
}

/* >>rollback --------------------------------------------------------------------------- */

/* Keeps the active points' state at the start of a mutating call, so a failure can put the
   sheet back exactly. Allocates only when the sheet has grown since the last call. */
static ash_result ash__snapshot(ash_sheet *s)
{
    ash__grid *g = &s->g;
    const ash__buf *b = &g->buf[s->cur];
    size_t n = (size_t)s->level_start[ASH_MAX_LEVEL + 1], k;
    if (n > s->snap_cap) {
        size_t cap = n + n / 2 + 16;
        int32_t *ij = (int32_t *)ash__alloc(&s->al, sizeof(int32_t) * 2 * cap);
        ash_real *st = ij ? (ash_real *)ash__alloc(&s->al, sizeof(ash_real) * 6 * cap) : NULL;
        if (!st) {
            ash__free(&s->al, ij, sizeof(int32_t) * 2 * cap);
            return ASH_ERR_NOMEM;
        }
        ash__free(&s->al, s->snap_ij, sizeof(int32_t) * 2 * s->snap_cap);
        ash__free(&s->al, s->snap_state, sizeof(ash_real) * 6 * s->snap_cap);
        s->snap_ij = ij;
        s->snap_state = st;
        s->snap_cap = cap;
    }
    for (k = 0; k < n; k++) {
        size_t i = (size_t)g->active[k];
        int ii, jj;
        ash_real *st = s->snap_state + 6 * k;
        ash__ij(g, i, &ii, &jj);
        s->snap_ij[2 * k] = ii;
        s->snap_ij[2 * k + 1] = jj;
        st[0] = b->x[i]; st[1] = b->y[i]; st[2] = b->z[i];
        st[3] = b->vx[i]; st[4] = b->vy[i]; st[5] = b->vz[i];
    }
    s->snap_n = n;
    s->snap_room = g->room;
    s->snap_finest = s->finest;
    s->snap_time = s->time;
    s->undo_n = 0;
    ash__bodies_snapshot(s, 0);
    return ASH_OK;
}

/* Undoes every level change since the snapshot and restores the state. The grid may keep a
   larger room: room is capacity, not state. */
static void ash__rollback(ash_sheet *s)
{
    ash__grid *g = &s->g;
    ash__buf *b;
    size_t k;
    while (s->undo_n > 0) {
        const ash__undo *u = &g->undo[--s->undo_n];
        int sh = g->room - u->room;
        size_t idx = ash__idx(g, u->i << sh, u->j << sh);
        /* a refinement made the point active, a removal (coarsening) made it virtual */
        if (u->old_level == ASH__INACTIVE && g->level[idx] != ASH__INACTIVE) ash__tree_remove(g, (int32_t)idx);
        if (u->old_level != ASH__INACTIVE && g->level[idx] == ASH__INACTIVE) ash__tree_insert(g, (int32_t)idx);
        g->level[idx] = u->old_level;
        g->flags[idx] &= (uint8_t)~ASH__FLAG_LOGGED;
    }
    memset(g->mark, 0, g->nodes);
    b = &g->buf[s->cur];
    for (k = 0; k < s->snap_n; k++) {
        int sh = g->room - s->snap_room;
        size_t i = ash__idx(g, s->snap_ij[2 * k] << sh, s->snap_ij[2 * k + 1] << sh);
        const ash_real *st = s->snap_state + 6 * k;
        b->x[i] = st[0]; b->y[i] = st[1]; b->z[i] = st[2];
        b->vx[i] = st[3]; b->vy[i] = st[4]; b->vz[i] = st[5];
        ash__pending_clear(b, i);
    }
    s->time = s->snap_time;
    ash__rebuild_lists(s);
    ash__compute_masses(s);
    {   /* the active set of the snapshot, built before with buffers that only grow: no allocation */
        ash_result r = ash__bend_update(s);
        ASH_ASSERT(r == ASH_OK);
        (void)r;
    }
    ash__bodies_snapshot(s, 1);
}

/* >>collide ---------------------------------------------------------------------------- */

/* Collision (Section 5). Points are spheres of radius desc.thickness. Primitive shapes use
   closed-form signed distances (exact, and far cheaper than a GJK/EPA query); hulls go through
   libccd's EPA, whose answers are not trusted: a non-finite or non-unit direction or depth is
   "no contact". A broad phase (the sheet's bounds against each body's bounds) means a scene
   pays only for bodies near the sheet. Thin features (pole tips, rims, box edges) are also
   tested against the sheet's triangles, so a pole between two particles cannot slip through;
   and the axis of every cylinder and capsule and the 12 edges of every box against the
   sheet's edges (an edge may not come nearer than radius + thickness, nor cross it) and the
   round shapes' axis ends against the triangles (an end that crossed a triangle in the
   sub-step puts it back over the end), so a pole or a box edge stays out of the sheet wherever
   it stands relative to the grid (tests/test_thin.c and bench_contacts count it). */

typedef struct ash__shape {
    ash_shape_type type;
    double c[3], R[9], r, he[3], hh;
    double *pts;
    int npts;
    uint32_t *faces;
    int nfaces;
    double wc[3], wR[9], box[6]; /* world frame at the current end-of-sub-step pose */
} ash__shape;

typedef struct ash__bstate { double pos[3], q[4], vel[3], w[3]; } ash__bstate;

struct ash__body {
    ash__shape *shapes;
    int nshapes;
    ash__bstate a, b, snap;      /* sub-step start, end, and call snapshot */
    double R[9], box[6];         /* rotation and bounds at b */
    int dynamic, use_gravity;
    int hosted;                  /* ash_set_body_pose drives it: it moves at its set velocities */
    double mass, inertia[3];
    ash_body_path_fn path;
    void *path_user;
    double mus, muk, e;
    double *feat;                /* body-frame feature points and outward normals, 6 each */
    int nfeat;
    int near;                    /* passed the broad phase this sub-step */
    double ma, mm;               /* Section 5: unrefined and actual mass touching, this sub-step */
    int contacts, last_contacts; /* point and feature contacts this step, and in the last one */
    double impulse[3], last_impulse[3]; /* impulse the body gave the sheet, N s */
    ash__bstate pin_end;         /* pins: the pose at the end of the sub-step, and its rotation */
    double pin_R[9];
    int pin_ready;               /* pin_end is this sub-step's */
};
typedef struct ash__body ash__body;

static void ash__quat_to_R(const double q[4], double R[9])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    R[0] = 1 - 2 * (y * y + z * z); R[1] = 2 * (x * y - w * z);     R[2] = 2 * (x * z + w * y);
    R[3] = 2 * (x * y + w * z);     R[4] = 1 - 2 * (x * x + z * z); R[5] = 2 * (y * z - w * x);
    R[6] = 2 * (x * z - w * y);     R[7] = 2 * (y * z + w * x);     R[8] = 1 - 2 * (x * x + y * y);
}
/* --- signed distances in the shape frame: distance to the surface (negative inside) and the
   outward unit normal --- */

static double ash__sdf_box(const double he[3], const double p[3], double n[3])
{
    double q[3], o[3], len2 = 0, qmax = -1e300;
    int k, kmax = 0;
    for (k = 0; k < 3; k++) {
        q[k] = fabs(p[k]) - he[k];
        o[k] = q[k] > 0 ? (p[k] < 0 ? -q[k] : q[k]) : 0;
        len2 += o[k] * o[k];
        if (q[k] > qmax) { qmax = q[k]; kmax = k; }
    }
    if (len2 > 0) {
        double len = sqrt(len2);
        for (k = 0; k < 3; k++) n[k] = o[k] / len;
        return len;
    }
    n[0] = n[1] = n[2] = 0;
    n[kmax] = p[kmax] < 0 ? -1 : 1;
    return qmax;
}

static double ash__sdf_capsule(double r, double hh, const double p[3], double n[3])
{
    double z = p[2] < -hh ? -hh : (p[2] > hh ? hh : p[2]), d[3], len;
    d[0] = p[0]; d[1] = p[1]; d[2] = p[2] - z;
    len = ash__norm(d);
    if (len > 0) { n[0] = d[0] / len; n[1] = d[1] / len; n[2] = d[2] / len; }
    else { n[0] = 1; n[1] = 0; n[2] = 0; }
    return len - r;
}

static double ash__sdf_cylinder(double r, double hh, const double p[3], double n[3])
{
    double rho = sqrt(p[0] * p[0] + p[1] * p[1]), dr = rho - r, dz = fabs(p[2]) - hh;
    double ux = rho > 0 ? p[0] / rho : 1, uy = rho > 0 ? p[1] / rho : 0, sz = p[2] < 0 ? -1 : 1;
    if (dr > 0 || dz > 0) {
        double a = dr > 0 ? dr : 0, b = dz > 0 ? dz : 0, d = sqrt(a * a + b * b);
        n[0] = a * ux / d; n[1] = a * uy / d; n[2] = b * sz / d;
        return d;
    }
    if (dr > dz) { n[0] = ux; n[1] = uy; n[2] = 0; return dr; }
    n[0] = 0; n[1] = 0; n[2] = sz;
    return dz;
}

#ifdef ASH_USE_CCD
#include <ccd/ccd.h>
/* libccd's precision is fixed when it is built (ccd/config.h): the depths below are compared
   with 1e-8 tolerances, which a single-precision build cannot meet. */
#if !defined(CCD_DOUBLE)
#error "ASH_USE_CCD needs libccd built in double precision (CCD_DOUBLE in ccd/config.h)"
#endif
typedef struct ash__ccd_point { ccd_vec3_t c; ccd_real_t r; } ash__ccd_point;
static void ash__ccd_hull_support(const void *obj, const ccd_vec3_t *dir, ccd_vec3_t *out)
{
    const ash__shape *h = (const ash__shape *)obj;
    double best = -1e300, d[3], lp[3], wp[3];
    int k, kb = 0;
    d[0] = ccdVec3X(dir); d[1] = ccdVec3Y(dir); d[2] = ccdVec3Z(dir);
    ash__mat_tvec(h->wR, d, lp);
    for (k = 0; k < h->npts; k++) {
        double v = ash__dot(h->pts + 3 * k, lp);
        if (v > best) { best = v; kb = k; }
    }
    ash__mat_vec(h->wR, h->pts + 3 * kb, wp);
    ccdVec3Set(out, (ccd_real_t)(wp[0] + h->wc[0]), (ccd_real_t)(wp[1] + h->wc[1]), (ccd_real_t)(wp[2] + h->wc[2]));
}
static void ash__ccd_point_support(const void *obj, const ccd_vec3_t *dir, ccd_vec3_t *out)
{
    const ash__ccd_point *p = (const ash__ccd_point *)obj;
    ccd_vec3_t d = *dir;
    ccdVec3Normalize(&d);
    ccdVec3Set(out, ccdVec3X(&p->c) + p->r * ccdVec3X(&d), ccdVec3Y(&p->c) + p->r * ccdVec3Y(&d),
               ccdVec3Z(&p->c) + p->r * ccdVec3Z(&d));
}
/* Penetration of a sphere (world centre x, radius r) into a hull by libccd's EPA. Returns the
   surface distance of the centre (r - depth) and the outward normal, or a large value when
   there is no contact or libccd's answer is not trustworthy. */
static double ash__ccd_hull(const ash__shape *h, const double x[3], double r, double n[3])
{
    ccd_t ccd;
    ash__ccd_point pt;
    ccd_real_t depth;
    ccd_vec3_t dir, pos;
    double len;
    int k;
    /* libccd squares coordinates: past about 1e150 they overflow and its EPA follows a NULL
       pointer (a fuzzed hull of 1e200 m crashed). Nothing there is a contact to trust. */
    for (k = 0; k < 3; k++)
        if (!(fabs(h->box[k]) < 1e100 && fabs(h->box[3 + k]) < 1e100 && fabs(x[k]) < 1e100)) return 1e300;
    CCD_INIT(&ccd);
    ccd.support1 = ash__ccd_hull_support;
    ccd.support2 = ash__ccd_point_support;
    ccd.max_iterations = 100;
    ccd.epa_tolerance = (ccd_real_t)1e-8;
    ccdVec3Set(&pt.c, (ccd_real_t)x[0], (ccd_real_t)x[1], (ccd_real_t)x[2]);
    pt.r = (ccd_real_t)r;
    if (ccdGJKPenetration(h, &pt, &ccd, &depth, &dir, &pos) != 0) return 1e300;
    n[0] = ccdVec3X(&dir); n[1] = ccdVec3Y(&dir); n[2] = ccdVec3Z(&dir);
    len = ash__norm(n);
    if (!ash__finite((double)depth) || !(depth >= 0) || !ash__finite(len) || fabs(len - 1.0) > 1e-3)
        return 1e300; /* untrusted: NaN, zero or non-unit direction */
    n[0] /= len; n[1] /= len; n[2] /= len;
    return r - (double)depth;
}
#endif

/* --- shapes: one row of operations per ash_shape_type --- */

/* Signed distances in the shape frame (p; outward unit normal n) of the primitives. */
static double ash__sphere_distance(const ash__shape *sh, const double p[3], double n[3])
{
    return ash__sdf_capsule(sh->r, 0.0, p, n);
}
static double ash__box_distance(const ash__shape *sh, const double p[3], double n[3])
{
    return ash__sdf_box(sh->he, p, n);
}
static double ash__capsule_distance(const ash__shape *sh, const double p[3], double n[3])
{
    return ash__sdf_capsule(sh->r, sh->hh, p, n);
}
static double ash__cylinder_distance(const ash__shape *sh, const double p[3], double n[3])
{
    return ash__sdf_cylinder(sh->r, sh->hh, p, n);
}
static double ash__plane_distance(const ash__shape *sh, const double p[3], double n[3])
{
    (void)sh;
    n[0] = 0; n[1] = 0; n[2] = 1;
    return p[2];
}

/* A hull's distance from world point x (a sphere of radius thickness) through libccd, or
   "far" without it. */
static double ash__hull_distance(const ash__shape *sh, const double x[3], double thickness, double n[3])
{
#ifdef ASH_USE_CCD
    return ash__ccd_hull(sh, x, thickness, n);
#else
    (void)sh; (void)x; (void)thickness; (void)n;
    return 1e300;
#endif
}

/* Half the world extent along axis k of the primitives, from row k of their world rotation. */
static double ash__sphere_extent(const ash__shape *sh, const double row[3])
{
    (void)row;
    return sh->r;
}
static double ash__box_extent(const ash__shape *sh, const double row[3])
{
    return fabs(row[0]) * sh->he[0] + fabs(row[1]) * sh->he[1] + fabs(row[2]) * sh->he[2];
}
static double ash__capsule_extent(const ash__shape *sh, const double row[3])
{
    return fabs(row[2]) * sh->hh + sh->r;
}
static double ash__cylinder_extent(const ash__shape *sh, const double row[3])
{
    return fabs(row[2]) * sh->hh + sh->r * sqrt(fabs(1 - row[2] * row[2]));
}

/* World bounds of the shapes without an extent: a plane is unbounded, a hull spans its points. */
static void ash__plane_bounds(ash__shape *sh)
{
    int k;
    for (k = 0; k < 3; k++) { sh->box[k] = -1e30; sh->box[3 + k] = 1e30; }
}
static void ash__hull_bounds(ash__shape *sh)
{
    int k, p;
    for (k = 0; k < 3; k++) { sh->box[k] = 1e300; sh->box[3 + k] = -1e300; }
    for (p = 0; p < sh->npts; p++) {
        double w[3];
        ash__mat_vec(sh->wR, sh->pts + 3 * p, w);
        for (k = 0; k < 3; k++) {
            if (w[k] + sh->wc[k] < sh->box[k]) sh->box[k] = w[k] + sh->wc[k];
            if (w[k] + sh->wc[k] > sh->box[3 + k]) sh->box[3 + k] = w[k] + sh->wc[k];
        }
    }
}

/* A hull's own fields: it needs libccd, points and valid face indices. */
static ash_result ash__hull_check(const ash_shape *sh)
{
#ifndef ASH_USE_CCD
    (void)sh;
    return ASH_ERR_UNAVAILABLE;
#else
    int k;
    if (!sh->points || sh->point_count < 1 || sh->point_count > 1000000) return ASH_ERR_RANGE;
    for (k = 0; k < 3 * sh->point_count; k++) if (!ash__finite(sh->points[k])) return ASH_ERR_NOT_FINITE;
    if (sh->face_count < 0 || (sh->face_count > 0 && !sh->faces)) return ASH_ERR_RANGE;
    for (k = 0; k < 3 * sh->face_count; k++) if (sh->faces[k] >= (uint32_t)sh->point_count) return ASH_ERR_RANGE;
    return ASH_OK;
#endif
}

static void ash__feat_push(double *f, int *n, const double p[3], const double nrm[3])
{
    double len = ash__norm(nrm);
    int k;
    if (f)
        for (k = 0; k < 3; k++) { f[6 * *n + k] = p[k]; f[6 * *n + 3 + k] = len > 0 ? nrm[k] / len : 0; }
    (*n)++;
}

/* Feature points of the shapes that have thin features, in the shape frame, at most cap (f
   NULL: only counted); each returns the count: box corners and samples along its thin edges,
   cylinder cap centres and the rims of thin ones, capsule tips, hull points. */
static int ash__box_features(const ash__shape *sh, double spacing, double *f, int cap)
{
    int n = 0, k, e, m;
    for (k = 0; k < 8 && n < cap; k++) {
        double p[3];
        p[0] = (k & 1 ? 1 : -1) * sh->he[0]; p[1] = (k & 2 ? 1 : -1) * sh->he[1]; p[2] = (k & 4 ? 1 : -1) * sh->he[2];
        ash__feat_push(f, &n, p, p);
    }
    for (e = 0; e < 12; e++) { /* 4 edges along each axis; only thin edges can slip between particles */
        int ax = e / 4, a1 = (ax + 1) % 3, a2 = (ax + 2) % 3, steps;
        double along = 2 * sh->he[ax] / spacing; /* a huge box must not overflow the int */
        if (sh->he[a1] > spacing && sh->he[a2] > spacing) continue;
        steps = along < 1e6 ? (int)along : 1000000; /* the samples stop at cap anyway */
        for (m = 1; m < steps && n < cap; m++) {
            double p[3], nr[3];
            p[ax] = -sh->he[ax] + 2 * sh->he[ax] * m / steps;
            p[a1] = (e & 1 ? 1 : -1) * sh->he[a1]; p[a2] = (e & 2 ? 1 : -1) * sh->he[a2];
            nr[ax] = 0; nr[a1] = p[a1]; nr[a2] = p[a2];
            ash__feat_push(f, &n, p, nr);
        }
    }
    return n;
}
static int ash__cylinder_features(const ash__shape *sh, double spacing, double *f, int cap)
{
    int n = 0, e, m, steps = 0;
    for (e = -1; e <= 1; e += 2) {
        double p[3], nr[3];
        p[0] = 0; p[1] = 0; p[2] = e * sh->hh; nr[0] = 0; nr[1] = 0; nr[2] = e;
        if (n < cap) ash__feat_push(f, &n, p, nr);
        if (sh->r > spacing) continue; /* a wide cap: particles cannot pass its rim */
        steps = (int)(2 * 3.14159265358979 * sh->r / spacing) + 4; /* r <= spacing: small */
        for (m = 0; m < steps && n < cap; m++) {
            double a = 2 * 3.14159265358979 * m / steps;
            p[0] = sh->r * cos(a); p[1] = sh->r * sin(a);
            nr[0] = cos(a); nr[1] = sin(a); nr[2] = e;
            ash__feat_push(f, &n, p, nr);
        }
    }
    return n;
}
static int ash__capsule_features(const ash__shape *sh, double spacing, double *f, int cap)
{
    int n = 0, e;
    (void)spacing;
    for (e = -1; e <= 1 && n < cap; e += 2) {
        double p[3], nr[3];
        p[0] = 0; p[1] = 0; p[2] = e * (sh->hh + sh->r); nr[0] = 0; nr[1] = 0; nr[2] = e;
        ash__feat_push(f, &n, p, nr);
    }
    return n;
}
static int ash__hull_features(const ash__shape *sh, double spacing, double *f, int cap)
{
    double c[3] = {0, 0, 0};
    int n = 0, k, m;
    (void)spacing;
    for (k = 0; k < sh->npts; k++) for (m = 0; m < 3; m++) c[m] += sh->pts[3 * k + m] / sh->npts;
    for (k = 0; k < sh->npts && n < cap; k++) {
        double nr[3];
        for (m = 0; m < 3; m++) nr[m] = sh->pts[3 * k + m] - c[m];
        ash__feat_push(f, &n, sh->pts + 3 * k, nr);
    }
    return n;
}

/* --- drawing: world triangles of a shape --- */

typedef struct ash__tri_out { float *t; int n, cap; } ash__tri_out;

static void ash__emit_tri(ash__tri_out *o, const double a[3], const double b[3], const double c[3])
{
    if (o->t && o->n < o->cap) {
        float *p = o->t + 9 * o->n;
        int k;
        for (k = 0; k < 3; k++) { p[k] = (float)a[k]; p[3 + k] = (float)b[k]; p[6 + k] = (float)c[k]; }
    }
    o->n++;
}

static void ash__to_world(const ash__shape *sh, const double l[3], double w[3])
{
    ash__mat_vec(sh->wR, l, w);
    w[0] += sh->wc[0]; w[1] += sh->wc[1]; w[2] += sh->wc[2];
}

/* A surface of revolution about the shape's z axis: radius(t) and z(t) for t in [0,1]. */
static void ash__emit_revolution(ash__tri_out *o, const ash__shape *sh, int seg, int rings, const double *rad, const double *z)
{
    int i, j;
    for (j = 0; j < rings; j++)
        for (i = 0; i < seg; i++) {
            double a0 = 2 * 3.14159265358979 * i / seg, a1 = 2 * 3.14159265358979 * (i + 1) / seg;
            double l[4][3], w[4][3];
            int k;
            l[0][0] = rad[j] * cos(a0); l[0][1] = rad[j] * sin(a0); l[0][2] = z[j];
            l[1][0] = rad[j] * cos(a1); l[1][1] = rad[j] * sin(a1); l[1][2] = z[j];
            l[2][0] = rad[j + 1] * cos(a1); l[2][1] = rad[j + 1] * sin(a1); l[2][2] = z[j + 1];
            l[3][0] = rad[j + 1] * cos(a0); l[3][1] = rad[j + 1] * sin(a0); l[3][2] = z[j + 1];
            for (k = 0; k < 4; k++) ash__to_world(sh, l[k], w[k]);
            ash__emit_tri(o, w[0], w[1], w[2]);
            ash__emit_tri(o, w[0], w[2], w[3]);
        }
}

/* A cuboid of half extents he in the shape frame: its 6 faces, or only its top one. */
static void ash__emit_cuboid(ash__tri_out *o, const ash__shape *sh, const double he[3], int top_only)
{
    static const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    double c[8][3];
    int k;
    for (k = 0; k < 8; k++) {
        double l[3];
        l[0] = (k & 1 ? 1 : -1) * he[0]; l[1] = (k & 2 ? 1 : -1) * he[1]; l[2] = (k & 4 ? 1 : -1) * he[2];
        ash__to_world(sh, l, c[k]);
    }
    for (k = 0; k < 6; k++) {
        if (top_only && k != 1) continue;
        ash__emit_tri(o, c[faces[k][0]], c[faces[k][1]], c[faces[k][2]]);
        ash__emit_tri(o, c[faces[k][0]], c[faces[k][2]], c[faces[k][3]]);
    }
}
static void ash__emit_box(ash__tri_out *o, const ash__shape *sh, int seg)
{
    (void)seg;
    ash__emit_cuboid(o, sh, sh->he, 0);
}
/* A plane is drawn as a 4 m x 4 m square about its centre. */
static void ash__emit_plane(ash__tri_out *o, const ash__shape *sh, int seg)
{
    static const double he[3] = {2.0, 2.0, 0.0};
    (void)seg;
    ash__emit_cuboid(o, sh, he, 1);
}

/* A hull's given faces (none given: nothing drawn). */
static void ash__emit_hull(ash__tri_out *o, const ash__shape *sh, int seg)
{
    int k, j;
    (void)seg;
    for (k = 0; k < sh->nfaces; k++) {
        double w[3][3];
        for (j = 0; j < 3; j++) ash__to_world(sh, sh->pts + 3 * sh->faces[3 * k + j], w[j]);
        ash__emit_tri(o, w[0], w[1], w[2]);
    }
}

static void ash__emit_cylinder(ash__tri_out *o, const ash__shape *sh, int seg)
{
    double rad[4], z[4];
    rad[0] = 0; z[0] = -sh->hh; rad[1] = sh->r; z[1] = -sh->hh;
    rad[2] = sh->r; z[2] = sh->hh; rad[3] = 0; z[3] = sh->hh;
    ash__emit_revolution(o, sh, seg, 3, rad, z);
}

/* Sphere and capsule: two hemispheres joined by a cylinder (of zero length for a sphere). */
static void ash__emit_round(ash__tri_out *o, const ash__shape *sh, int seg)
{
    double rad[34], z[34];
    int j, rings = 16;
    for (j = 0; j <= rings; j++) {
        double a = 3.14159265358979 * j / rings - 0.5 * 3.14159265358979;
        rad[j + (j > rings / 2)] = sh->r * cos(a);
        z[j + (j > rings / 2)] = sh->r * sin(a) + (j > rings / 2 ? sh->hh : -sh->hh);
    }
    rad[rings / 2 + 1] = sh->r; z[rings / 2 + 1] = sh->hh;
    ash__emit_revolution(o, sh, seg, rings + 1, rad, z);
}

/* What the library does with a shape type, one row per ash_shape_type in order (a NULL
   column: the type has none of it):
     distance    signed distance and outward normal in the shape frame (primitives), or
     world_distance  the same from a world point (hulls, through libccd)
     extent      half its world extent along an axis (primitives), or
     bounds      its world bounds directly
     features    thin features a pole could slip through between particles (shape frame)
     emit        world triangles for drawing
     check       validation of the type's own fields (beyond the common ones)
     owns_points ash_add_body copies points and faces */
typedef struct ash__shape_ops {
    double (*distance)(const ash__shape *sh, const double p[3], double n[3]);
    double (*world_distance)(const ash__shape *sh, const double x[3], double thickness, double n[3]);
    double (*extent)(const ash__shape *sh, const double row[3]);
    void (*bounds)(ash__shape *sh);
    int (*features)(const ash__shape *sh, double spacing, double *f, int cap);
    void (*emit)(ash__tri_out *o, const ash__shape *sh, int seg);
    ash_result (*check)(const ash_shape *sh);
    int (*edges)(const ash__shape *sh, double *seg, int cap); /* sharp edges, shape frame, 6 doubles each */
    int owns_points;
} ash__shape_ops;

/* A box's 12 edges. */
static int ash__box_edges(const ash__shape *sh, double *seg, int cap)
{
    int n = 0, ax, s1, s2;
    for (ax = 0; ax < 3; ax++)
        for (s1 = -1; s1 <= 1; s1 += 2)
            for (s2 = -1; s2 <= 1; s2 += 2) {
                int a1 = (ax + 1) % 3, a2 = (ax + 2) % 3;
                double *e = seg + 6 * n;
                if (n >= cap) return n;
                e[ax] = -sh->he[ax]; e[3 + ax] = sh->he[ax];
                e[a1] = e[3 + a1] = s1 * sh->he[a1];
                e[a2] = e[3 + a2] = s2 * sh->he[a2];
                n++;
            }
    return n;
}

/* A cylinder's two rims, as 16 chords each. */
static int ash__cylinder_edges(const ash__shape *sh, double *seg, int cap)
{
    int n = 0, r, k;
    for (r = -1; r <= 1; r += 2)
        for (k = 0; k < 16 && n < cap; k++, n++) {
            double a0 = 2 * ASH__PI * k / 16, a1 = 2 * ASH__PI * (k + 1) / 16, *e = seg + 6 * n;
            e[0] = sh->r * cos(a0); e[1] = sh->r * sin(a0); e[2] = r * sh->hh;
            e[3] = sh->r * cos(a1); e[4] = sh->r * sin(a1); e[5] = r * sh->hh;
        }
    return n;
}

static const ash__shape_ops ash__shape_table[] = { /* distance, world_distance, extent, bounds,
                                                       features, emit, check, edges, owns_points */
    /* ASH_SHAPE_SPHERE */
    {ash__sphere_distance, NULL, ash__sphere_extent, NULL, NULL, ash__emit_round, NULL, NULL, 0},
    /* ASH_SHAPE_BOX */
    {ash__box_distance, NULL, ash__box_extent, NULL, ash__box_features, ash__emit_box, NULL, ash__box_edges, 0},
    /* ASH_SHAPE_CAPSULE */
    {ash__capsule_distance, NULL, ash__capsule_extent, NULL, ash__capsule_features, ash__emit_round, NULL, NULL, 0},
    /* ASH_SHAPE_CYLINDER */
    {ash__cylinder_distance, NULL, ash__cylinder_extent, NULL, ash__cylinder_features, ash__emit_cylinder, NULL,
     ash__cylinder_edges, 0},
    /* ASH_SHAPE_PLANE */
    {ash__plane_distance, NULL, NULL, ash__plane_bounds, NULL, ash__emit_plane, NULL, NULL, 0},
    /* ASH_SHAPE_HULL: its vertices are features; its edges are not listed (coarsening keeps a
       patch over a hull's vertex, not over the middle of an edge) */
    {NULL, ash__hull_distance, NULL, ash__hull_bounds, ash__hull_features, ash__emit_hull, ash__hull_check, NULL, 1}
};
typedef char ash__shape_table_covers_the_enum[sizeof ash__shape_table / sizeof ash__shape_table[0] ==
                                              ASH_SHAPE_COUNT ? 1 : -1];

static const ash__shape_ops *ash__ops(const ash__shape *sh) { return &ash__shape_table[sh->type]; }

/* Distance from world point x to shape sh's surface (negative inside), outward world normal. */
static double ash__shape_distance(const ash__shape *sh, const double x[3], double thickness, double n[3])
{
    const ash__shape_ops *op = ash__ops(sh);
    double d[3], p[3], ln[3], dist;
    if (op->world_distance) return op->world_distance(sh, x, thickness, n);
    d[0] = x[0] - sh->wc[0]; d[1] = x[1] - sh->wc[1]; d[2] = x[2] - sh->wc[2];
    ash__mat_tvec(sh->wR, d, p);
    dist = op->distance(sh, p, ln);
    ash__mat_vec(sh->wR, ln, n);
    return dist;
}

/* World bounds of a shape at its world pose. */
static void ash__shape_bounds(ash__shape *sh)
{
    const ash__shape_ops *op = ash__ops(sh);
    int k;
    if (op->bounds) { op->bounds(sh); return; }
    for (k = 0; k < 3; k++) {
        double e = op->extent(sh, sh->wR + 3 * k);
        sh->box[k] = sh->wc[k] - e;
        sh->box[3 + k] = sh->wc[k] + e;
    }
}

/* Feature points of a shape in its own frame, at most cap (f NULL: only counted); returns
   the count. */
static int ash__shape_features(const ash__shape *sh, double spacing, double *f, int cap)
{
    const ash__shape_ops *op = ash__ops(sh);
    return op->features ? op->features(sh, spacing, f, cap) : 0;
}

/* Places every shape of a body at pose st and updates the body's bounds. */
static void ash__body_pose(ash__body *b, const ash__bstate *st)
{
    int i, k;
    ash__quat_to_R(st->q, b->R);
    for (k = 0; k < 3; k++) { b->box[k] = 1e300; b->box[3 + k] = -1e300; }
    for (i = 0; i < b->nshapes; i++) {
        ash__shape *sh = &b->shapes[i];
        ash__mat_vec(b->R, sh->c, sh->wc);
        for (k = 0; k < 3; k++) sh->wc[k] += st->pos[k];
        ash__mat_mul(b->R, sh->R, sh->wR);
        ash__shape_bounds(sh);
        for (k = 0; k < 3; k++) {
            if (sh->box[k] < b->box[k]) b->box[k] = sh->box[k];
            if (sh->box[3 + k] > b->box[3 + k]) b->box[3 + k] = sh->box[3 + k];
        }
    }
}

static void ash__quat_normalize(double q[4])
{
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    int k;
    for (k = 0; k < 4; k++) q[k] /= n;
}

/* Angular velocity that turns q0 into q1 in dt (world frame). */
static void ash__quat_omega(const double q0[4], const double q1[4], double dt, double w[3])
{
    /* dq = q1 * conj(q0) */
    double a = q1[0], b = q1[1], c = q1[2], d = q1[3];
    double e = q0[0], f = -q0[1], g = -q0[2], h = -q0[3];
    double dw = a * e - b * f - c * g - d * h, dx = a * f + b * e + c * h - d * g;
    double dy = a * g - b * h + c * e + d * f, dz = a * h + b * g - c * f + d * e;
    double s = sqrt(dx * dx + dy * dy + dz * dz), ang;
    if (dw < 0) { dw = -dw; dx = -dx; dy = -dy; dz = -dz; }
    if (s < 1e-300) { w[0] = w[1] = w[2] = 0; return; }
    ang = 2 * atan2(s, dw);
    w[0] = dx / s * ang / dt; w[1] = dy / s * ang / dt; w[2] = dz / s * ang / dt;
}

/* End-of-sub-step state of a body from its start state: a kinematic body follows its path,
   a dynamic one moves ballistically (symplectic Euler; contacts add impulses afterwards). */
static void ash__body_end_state(ash_sheet *s, const ash__body *b, double t, double dtf, ash__bstate *e)
{
    int k;
    if (b->path) {
        double pose[7];
        b->path(b->path_user, t + dtf, e->pos, e->q);
        memcpy(pose, e->pos, sizeof e->pos);
        memcpy(pose + 3, e->q, sizeof e->q);
        ash__note_garbage(s, pose, 7, "the path of body %d returned a pose with NaN or infinity at t = %g s", (int)(b - s->bodies), t + dtf);
        ash__quat_normalize(e->q);
        for (k = 0; k < 3; k++) e->vel[k] = (e->pos[k] - b->a.pos[k]) / dtf;
        ash__quat_omega(b->a.q, e->q, dtf, e->w);
    } else if (b->dynamic || b->hosted) {
        double q[4], w[3];
        *e = b->a;
        if (b->dynamic && b->use_gravity)
            for (k = 0; k < 3; k++) e->vel[k] += s->desc.gravity[k] * dtf;
        for (k = 0; k < 3; k++) e->pos[k] += e->vel[k] * dtf;
        w[0] = e->w[0]; w[1] = e->w[1]; w[2] = e->w[2];
        q[0] = b->a.q[0] + 0.5 * dtf * (-w[0] * b->a.q[1] - w[1] * b->a.q[2] - w[2] * b->a.q[3]);
        q[1] = b->a.q[1] + 0.5 * dtf * (w[0] * b->a.q[0] + w[1] * b->a.q[3] - w[2] * b->a.q[2]);
        q[2] = b->a.q[2] + 0.5 * dtf * (-w[0] * b->a.q[3] + w[1] * b->a.q[0] + w[2] * b->a.q[1]);
        q[3] = b->a.q[3] + 0.5 * dtf * (w[0] * b->a.q[2] - w[1] * b->a.q[1] + w[2] * b->a.q[0]);
        ash__quat_normalize(q);
        for (k = 0; k < 4; k++) e->q[k] = q[k];
    } else {
        *e = b->a;
    }
}

static void ash__body_advance(ash_sheet *s, ash__body *b, double t, double dtf)
{
    ash__body_end_state(s, b, t, dtf, &b->b);
    ash__body_pose(b, &b->b);
}

/* The pose at t + dtf of every body that holds a pin, once per sub-step however many pins it
   holds (from the pose at the sub-step's start, as ash__body_advance will move it; a dynamic
   body's contact impulses of this sub-step come after, so its pins follow them one sub-step
   late). */
static void ash__pin_bodies_prepare(ash_sheet *s, double t, double dtf)
{
    int c;
    for (c = 0; c < s->nbodies; c++) s->bodies[c].pin_ready = 0;
    for (c = 0; c < s->nclamps; c++) {
        ash__body *b;
        if (s->clamps[c].body < 0) continue;
        b = &s->bodies[s->clamps[c].body];
        if (b->pin_ready) continue;
        ash__body_end_state(s, b, t, dtf, &b->pin_end);
        ash__quat_to_R(b->pin_end.q, b->pin_R);
        b->pin_ready = 1;
    }
}

/* A pin on a body: its offset carried by the pose ash__pin_bodies_prepare found. */
static void ash__pin_body_target(const ash_sheet *s, const ash__clamp *cl, double p[3])
{
    const ash__body *b = &s->bodies[cl->body];
    ASH_ASSERT(b->pin_ready);
    ash__mat_vec(b->pin_R, cl->offset, p);
    p[0] += b->pin_end.pos[0]; p[1] += b->pin_end.pos[1]; p[2] += b->pin_end.pos[2];
}

/* World inverse inertia applied to a vector: R diag(1/I) R^T v. */
static void ash__inv_inertia(const ash__body *b, const double v[3], double o[3])
{
    double l[3];
    int k;
    ash__mat_tvec(b->R, v, l);
    for (k = 0; k < 3; k++) l[k] = b->inertia[k] > 0 ? l[k] / b->inertia[k] : 0;
    ash__mat_vec(b->R, l, o);
}

static void ash__body_point_velocity(const ash__body *b, const double x[3], double v[3])
{
    double r[3], wr[3];
    r[0] = x[0] - b->b.pos[0]; r[1] = x[1] - b->b.pos[1]; r[2] = x[2] - b->b.pos[2];
    ash__cross(b->b.w, r, wr);
    v[0] = b->b.vel[0] + wr[0]; v[1] = b->b.vel[1] + wr[1]; v[2] = b->b.vel[2] + wr[2];
}

/* Area a point stands for: its lumped share of the adaptive mesh (under the consistent rule,
   mass / density), so the areas of any set of points add up to the area they cover. */
static double ash__point_area(const ash_sheet *s, size_t idx) { return s->g.area[idx]; }

/* Removes the approaching normal velocity of a relative velocity vr (with restitution) and
   applies Coulomb friction: sticks while |vt| <= mu_s dvn, else slides with mu_k dvn taken off.
   Returns the normal speed change dvn. */
static double ash__contact_velocity(const ash__body *b, const double n[3], double vr[3])
{
    double vn = ash__dot(vr, n), dvn, vt[3], lt;
    int k;
    if (vn >= 0) return 0;
    dvn = -(1 + b->e) * vn;
    for (k = 0; k < 3; k++) vr[k] += dvn * n[k];
    vn = ash__dot(vr, n);
    for (k = 0; k < 3; k++) vt[k] = vr[k] - vn * n[k];
    lt = ash__norm(vt);
    if (lt <= b->mus * dvn) {
        for (k = 0; k < 3; k++) vr[k] -= vt[k];
    } else if (lt > 0) {
        double f = b->muk * dvn / lt;
        if (f > 1) f = 1;
        for (k = 0; k < 3; k++) vr[k] -= f * vt[k];
    }
    return dvn;
}

/* Impulse between a particle (represented mass m_eff, Section 5) and a dynamic body at world
   point x along normal n: inelastic with restitution, Coulomb-limited tangential part. The
   particle's velocity change is J / m_eff; the body receives -J. */
static void ash__dynamic_impulse(ash__body *b, const double x[3], const double n[3], double m_eff,
                                 const double vp[3], double J[3])
{
    double vb[3], vr[3], r[3], rn[3], t1[3], kn, vn, jn, vt[3], lt;
    int k;
    J[0] = J[1] = J[2] = 0;
    ash__body_point_velocity(b, x, vb);
    for (k = 0; k < 3; k++) { vr[k] = vp[k] - vb[k]; r[k] = x[k] - b->b.pos[k]; }
    vn = ash__dot(vr, n);
    if (vn >= 0) return;
    ash__cross(r, n, rn);
    ash__inv_inertia(b, rn, t1);
    ash__cross(t1, r, rn);
    kn = 1 / m_eff + 1 / b->mass + ash__dot(rn, n);
    jn = -(1 + b->e) * vn / kn;
    for (k = 0; k < 3; k++) vt[k] = vr[k] - vn * n[k];
    lt = ash__norm(vt);
    for (k = 0; k < 3; k++) J[k] = jn * n[k];
    if (lt > 0) {
        /* tangential impulse that stops sliding, limited by the friction cone */
        double jt = lt / (1 / m_eff + 1 / b->mass), f;
        f = jt <= b->mus * jn ? jt : b->muk * jn;
        for (k = 0; k < 3; k++) J[k] -= f * vt[k] / lt;
    }
}

static void ash__body_apply(ash__body *b, const double x[3], const double J[3])
{
    double r[3], rj[3], dw[3];
    int k;
    for (k = 0; k < 3; k++) { b->b.vel[k] -= J[k] / b->mass; r[k] = x[k] - b->b.pos[k]; }
    ash__cross(r, J, rj);
    ash__inv_inertia(b, rj, dw);
    for (k = 0; k < 3; k++) b->b.w[k] -= dw[k];
}

/* A contact's share of its body's tally: one contact, impulse J given to the sheet. */
static void ash__tally_contact(ash__body *bd, const double J[3])
{
    bd->contacts++;
    bd->impulse[0] += J[0]; bd->impulse[1] += J[1]; bd->impulse[2] += J[2];
}

/* Point contact: push the particle out along n and fix its velocity against the body's. For an
   explicit integrator the velocity the particle is owed (pending) is folded in at contact, so a
   mass with a long period does not carry an approaching velocity into the next sub-step. */
static void ash__point_contact(ash_sheet *s, ash__buf *b, size_t i, ash__body *bd, const double n[3], double dist)
{
    double pen = s->desc.thickness - dist, x[3], v[3], vb[3], vr[3], v0[3], J[3], m_eff = s->g.mass[i];
    int k;
    b->x[i] += pen * n[0]; b->y[i] += pen * n[1]; b->z[i] += pen * n[2];
    x[0] = b->x[i]; x[1] = b->y[i]; x[2] = b->z[i];
    ash__pending_take(b, i, v);
    v0[0] = v[0]; v0[1] = v[1]; v0[2] = v[2];
    if (bd->dynamic) {
        m_eff = s->g.mass[i] * (bd->mm > 0 ? bd->ma / bd->mm : 1.0);
        ash__dynamic_impulse(bd, x, n, m_eff, v, J);
        for (k = 0; k < 3; k++) v[k] += J[k] / m_eff;
        ash__body_apply(bd, x, J);
    } else {
        ash__body_point_velocity(bd, x, vb);
        for (k = 0; k < 3; k++) vr[k] = v[k] - vb[k];
        ash__contact_velocity(bd, n, vr);
        for (k = 0; k < 3; k++) v[k] = vb[k] + vr[k];
    }
    b->vx[i] = v[0]; b->vy[i] = v[1]; b->vz[i] = v[2];
    s->stats.contacts++;
    for (k = 0; k < 3; k++) J[k] = m_eff * (v[k] - v0[k]);
    ash__tally_contact(bd, J);
    s->g.touched[i] = 1;
}

static int ash__box_overlap(const double a[6], const double b[6], double margin)
{
    return a[0] - margin <= b[3] && b[0] <= a[3] + margin && a[1] - margin <= b[4] &&
           b[1] <= a[4] + margin && a[2] - margin <= b[5] && b[2] <= a[5] + margin;
}
static int ash__box_has(const double b[6], const double x[3], double margin)
{
    return x[0] >= b[0] - margin && x[0] <= b[3] + margin && x[1] >= b[1] - margin &&
           x[1] <= b[4] + margin && x[2] >= b[2] - margin && x[2] <= b[5] + margin;
}

/* Tests one point against every shape of a body; with respond 0 it only tallies the touching
   mass for Section 5's ratio. */
static void ash__point_vs_body(ash_sheet *s, ash__buf *b, size_t i, ash__body *bd, int respond)
{
    double th = s->desc.thickness, x[3], n[3], d;
    int k;
    x[0] = b->x[i]; x[1] = b->y[i]; x[2] = b->z[i];
    if (!ash__box_has(bd->box, x, th)) return;
    for (k = 0; k < bd->nshapes; k++) {
        const ash__shape *sh = &bd->shapes[k];
        if (!ash__box_has(sh->box, x, th)) continue;
        s->stats.collision_tests++;
        d = ash__shape_distance(sh, x, th, n);
        if (!(d < th * (1.0 + 1e-9))) continue; /* resting at the thickness (where the push-out left it) keeps its friction */
        if (!respond) {
            bd->ma += s->density * ash__point_area(s, i);
            bd->mm += s->g.mass[i];
            return;
        }
        ash__point_contact(s, b, i, bd, n, d);
        x[0] = b->x[i]; x[1] = b->y[i]; x[2] = b->z[i];
    }
}

/* --- thin features against the sheet's triangles --- */

static void ash__leaf_collect(ash_sheet *s, void *ctx, int i, int j, int lev)
{
    ash__grid *g = &s->g;
    (void)ctx;
    g->leaf[3 * g->nleaf] = i;
    g->leaf[3 * g->nleaf + 1] = j;
    g->leaf[3 * g->nleaf + 2] = lev;
    g->nleaf++;
}

static void ash__ensure_leaves(ash_sheet *s)
{
    if (s->g.leaf_valid) return;
    s->g.nleaf = 0;
    ash__walk_leaves(s, NULL, ash__leaf_collect);
    s->g.leaf_valid = 1;
}

static void ash__leaf_corners(const ash_sheet *s, const ash__buf *b, int l, double P[4][6], int ci[4], int cj[4])
{
    const int32_t *lf = s->g.leaf + 3 * l;
    int k;
    ash__cell_corners(lf[0], lf[1], 1 << (s->g.room - lf[2]), ci, cj);
    for (k = 0; k < 4; k++) ash__state_at(s, b, ci[k], cj[k], P[k]);
}

static void ash__hash_build(ash_sheet *s, double margin);
struct ash__body;
static void ash__feature_bounds(const struct ash__body *bd, double box[6]);
static void ash__all_feature_bounds(const ash_sheet *s, double box[6]);

/* Bounds of the leaf cells below level `below` at the end of the sub-step, listed in
   near_leaf and, with hash set, binned for point queries within `margin`; the other leaves get
   empty boxes and stay out of both. */
static void ash__leaf_boxes(ash_sheet *s, const ash__buf *b, double margin, int below, int hash)
{
    int l, k, m, q, nb = 0;
    double fbox[64][6], reach[ASH_MAX_LEVEL + 1];
    ash__ensure_leaves(s);
    s->g.nnear = 0;
    for (q = 0; q < s->nbodies && nb < 64; q++)
        if (s->bodies[q].near && s->bodies[q].nfeat) ash__feature_bounds(&s->bodies[q], fbox[nb++]);
    if (nb == 64 || s->nbodies > 64) { nb = 1; ash__all_feature_bounds(s, fbox[0]); }
    for (l = 0; l <= ASH_MAX_LEVEL; l++) reach[l] = 2.0 * (s->hx + s->hy) * ldexp(1.0, -l) + margin;
    for (l = 0; l < s->g.nleaf; l++) {
        double P[4][6];
        int ci[4], cj[4];
        float *bx = s->g.leaf_box + 6 * l;
        const int32_t *lf = s->g.leaf + 3 * l;
        /* a leaf whose first corner is far from every feature cannot touch one: its extent is
           at most its diagonal stretched 2x; such leaves get an empty box and stay out of the hash */
        q = nb;
        if (lf[2] < below) {
            ash__state_at(s, b, lf[0], lf[1], P[0]);
            for (q = 0; q < nb && !ash__box_has(fbox[q], P[0], reach[lf[2]]); q++) continue;
        }
        if (q == nb) {
            for (m = 0; m < 3; m++) { bx[m] = 1e30f; bx[3 + m] = -1e30f; }
            continue;
        }
        s->g.near_leaf[s->g.nnear++] = l;
        ash__leaf_corners(s, b, l, P, ci, cj);
        for (m = 0; m < 3; m++) {
            double lo = P[0][m], hi = P[0][m];
            for (k = 1; k < 4; k++) { if (P[k][m] < lo) lo = P[k][m]; if (P[k][m] > hi) hi = P[k][m]; }
            bx[m] = (float)lo; bx[3 + m] = (float)hi;
        }
    }
    if (hash) ash__hash_build(s, margin);
}

/* Cell range of a box in the leaf hash. */
static void ash__hash_range(const ash__grid *g, const float *b, double margin, int lo[3], int hi[3])
{
    int k;
    for (k = 0; k < 3; k++) {
        double a = floor((b[k] - margin - g->hash_lo[k]) / g->hash_cell);
        double c = floor((b[3 + k] + margin - g->hash_lo[k]) / g->hash_cell);
        /* clamp in double first: a diverging state must not overflow the int conversion */
        lo[k] = !(a > 0) ? 0 : (a >= g->hash_dim[k] ? g->hash_dim[k] - 1 : (int)a);
        hi[k] = !(c > 0) ? 0 : (c >= g->hash_dim[k] ? g->hash_dim[k] - 1 : (int)c);
    }
}

/* Bins every leaf into the cells its bounds (plus margin) overlap: two counting passes, no
   allocation. The cell grows until the bins fit the arrays. */
static void ash__hash_build(ash_sheet *s, double margin)
{
    ash__grid *g = &s->g;
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300}, cell;
    int l, k, pass, cap_cells = 4 * (int)g->core_nodes, cap_items = 16 * (int)g->core_nodes;
    for (l = 0; l < g->nleaf; l++)
        for (k = 0; k < 3 && g->leaf_box[6 * l] <= g->leaf_box[6 * l + 3]; k++) {
            if (g->leaf_box[6 * l + k] < lo[k]) lo[k] = g->leaf_box[6 * l + k];
            if (g->leaf_box[6 * l + 3 + k] > hi[k]) hi[k] = g->leaf_box[6 * l + 3 + k];
        }
    cell = 2.0 * (s->hx > s->hy ? s->hx : s->hy) * ldexp(1.0, -s->finest) + 2 * margin;
    for (k = 0; k < 3; k++)
        if (!ash__finite(hi[k] - lo[k]) || hi[k] < lo[k]) { lo[k] = 0; hi[k] = 0; } /* caught later by the finite check */
    for (;;) {
        double cells = 1, items = 0;
        for (k = 0; k < 3; k++) cells *= floor((hi[k] - lo[k] + 2 * margin) / cell) + 1;
        if (cells <= cap_cells) {
            for (k = 0; k < 3; k++) {
                g->hash_lo[k] = lo[k] - margin;
                g->hash_dim[k] = (int)((hi[k] - lo[k] + 2 * margin) / cell) + 1;
            }
            g->hash_cell = cell;
            for (l = 0; l < g->nleaf && items <= cap_items; l++) {
                int a[3], b[3];
                if (g->leaf_box[6 * l] > g->leaf_box[6 * l + 3]) continue;
                ash__hash_range(g, g->leaf_box + 6 * l, margin, a, b);
                items += (double)(b[0] - a[0] + 1) * (b[1] - a[1] + 1) * (b[2] - a[2] + 1);
            }
            if (items <= cap_items) break;
        }
        cell *= 1.5;
    }
    for (pass = 0; pass < 2; pass++) {
        int ncell = g->hash_dim[0] * g->hash_dim[1] * g->hash_dim[2];
        if (pass == 0) memset(g->hash_start, 0, sizeof(int32_t) * (size_t)(ncell + 1));
        for (l = 0; l < g->nleaf; l++) {
            int a[3], b[3], x, y, z;
            if (g->leaf_box[6 * l] > g->leaf_box[6 * l + 3]) continue;
            ash__hash_range(g, g->leaf_box + 6 * l, margin, a, b);
            for (z = a[2]; z <= b[2]; z++)
                for (y = a[1]; y <= b[1]; y++)
                    for (x = a[0]; x <= b[0]; x++) {
                        int c = (z * g->hash_dim[1] + y) * g->hash_dim[0] + x;
                        if (pass == 0) g->hash_start[c + 1]++;
                        else g->hash_items[g->hash_start[c]++] = l;
                    }
        }
        if (pass == 0) for (k = 0; k < ncell; k++) g->hash_start[k + 1] += g->hash_start[k];
        else { for (k = ncell; k > 0; k--) g->hash_start[k] = g->hash_start[k - 1]; g->hash_start[0] = 0; }
    }
}

/* The leaves binned in the cell that holds x: [*first, *last) of hash_items. */
static int ash__hash_query(const ash__grid *g, const double x[3], int *first, int *last)
{
    int c[3], k;
    for (k = 0; k < 3; k++) {
        double ck = floor((x[k] - g->hash_lo[k]) / g->hash_cell); /* range first: x may be 1e300 */
        if (!(ck >= 0.0 && ck < (double)g->hash_dim[k])) return 0;
        c[k] = (int)ck;
    }
    k = (c[2] * g->hash_dim[1] + c[1]) * g->hash_dim[0] + c[0];
    *first = g->hash_start[k];
    *last = g->hash_start[k + 1];
    return 1;
}

static int ash__leaf_near(const ash_sheet *s, int l, const double x[3], double margin)
{
    const float *b = s->g.leaf_box + 6 * l;
    return x[0] >= b[0] - margin && x[0] <= b[3] + margin && x[1] >= b[1] - margin &&
           x[1] <= b[4] + margin && x[2] >= b[2] - margin && x[2] <= b[5] + margin;
}

/* Signed distance d of f from the plane of triangle (a, b, c) along its winding normal n, and
   the barycentric coordinates w of f's projection. Returns 0 for a degenerate triangle. */
static int ash__tri_project(const double *a, const double *b, const double *c, const double f[3],
                            double n[3], double *d, double w[3])
{
    double e1[3], e2[3], v[3], len, d00, d01, d11, d20, d21, den;
    int k;
    for (k = 0; k < 3; k++) { e1[k] = b[k] - a[k]; e2[k] = c[k] - a[k]; v[k] = f[k] - a[k]; }
    ash__cross(e1, e2, n);
    len = ash__norm(n);
    if (!(len > 1e-300)) return 0;
    for (k = 0; k < 3; k++) n[k] /= len;
    *d = ash__dot(v, n);
    d00 = ash__dot(e1, e1); d01 = ash__dot(e1, e2); d11 = ash__dot(e2, e2);
    d20 = ash__dot(v, e1); d21 = ash__dot(v, e2);
    den = d00 * d11 - d01 * d01;
    if (!(den > 0)) return 0;
    w[1] = (d11 * d20 - d01 * d21) / den;
    w[2] = (d00 * d21 - d01 * d20) / den;
    w[0] = 1 - w[1] - w[2];
    return 1;
}

/* Pushes the masses behind a point of the sheet (weights mx) so that the point moves by dx along
   n and its velocity becomes the contact's; returns the momentum given to them, in true
   (unrefined) mass, for a dynamic body's reaction. */
static void ash__mix_respond(ash_sheet *s, ash__buf *b, ash__mix *mx, const double n[3], double dx,
                             ash__body *bd, const double f[3], double Jtrue[3])
{
    double w2 = 0, V[3] = {0, 0, 0}, vb[3], vr[3], dV[3];
    int k, m;
    Jtrue[0] = Jtrue[1] = Jtrue[2] = 0;
    for (k = 0; k < mx->n; k++) {
        size_t i = mx->idx[k];
        if (s->g.flags[i] & ASH__FLAG_CLAMPED) { mx->w[k] = 0; continue; }
        ash__pending_fold(b, i);
        w2 += mx->w[k] * mx->w[k];
        V[0] += mx->w[k] * b->vx[i]; V[1] += mx->w[k] * b->vy[i]; V[2] += mx->w[k] * b->vz[i];
    }
    if (!(w2 > 0)) return;
    ash__body_point_velocity(bd, f, vb);
    for (m = 0; m < 3; m++) vr[m] = V[m] - vb[m];
    ash__contact_velocity(bd, n, vr);
    for (m = 0; m < 3; m++) dV[m] = vb[m] + vr[m] - V[m];
    for (k = 0; k < mx->n; k++) {
        size_t i = mx->idx[k];
        double c = mx->w[k] / w2, mt = s->density * ash__point_area(s, i);
        if (c == 0) continue;
        b->x[i] += c * dx * n[0]; b->y[i] += c * dx * n[1]; b->z[i] += c * dx * n[2];
        b->vx[i] += c * dV[0]; b->vy[i] += c * dV[1]; b->vz[i] += c * dV[2];
        for (m = 0; m < 3; m++) Jtrue[m] += mt * c * dV[m];
        s->g.touched[i] = 1;
    }
    ash__tally_contact(bd, Jtrue);
}

/* A feature point f of a body (f0 at the sub-step start) against one triangle of a leaf. The
   sheet must stay at least `thickness` on f's outer side (the side nf points to); a triangle
   that was already more than that on the inner side at the start is not ours to move. The side
   is decided once, from the triangle at the start: a triangle standing edge-on to nf (the sheet
   hanging beside a pole's top) may turn across nf during the sub-step, and judging the end on
   its own would throw it across the feature (centimetres at once, pumping energy in). */
static int ash__feature_triangle(ash_sheet *s, ash__body *bd, const double f[3], const double f0[3],
                                 const double nf[3], double P[4][6], double P0[4][6], const int ci[4],
                                 const int cj[4], const int tri[3])
{
    double N[3], N0[3], n[3], d, d0, side, gap, w[3], w0[3], th = s->desc.thickness, J[3];
    ash__mix mx;
    int k;
    if (!ash__tri_project(P[tri[0]], P[tri[1]], P[tri[2]], f, N, &d, w)) return 0;
    if (w[0] < -1e-9 || w[1] < -1e-9 || w[2] < -1e-9) return 0;
    if (!ash__tri_project(P0[tri[0]], P0[tri[1]], P0[tri[2]], f0, N0, &d0, w0)) return 0;
    side = ash__dot(N0, nf) > 0 ? -1.0 : 1.0; /* f below the sheet when the sheet is outside */
    if (side * d0 < -th) return 0;
    if (ash__dot(N, N0) < 0) side = ash__dot(N, nf) > 0 ? -1.0 : 1.0; /* turned over: nf decides */
    gap = side * d;                           /* how far the sheet is on f's outer side */
    if (gap >= th) return 0;
    for (k = 0; k < 3; k++) n[k] = -side * N[k];
    mx.n = 0;
    for (k = 0; k < 3; k++) ash__mix_add(s, &mx, ci[tri[k]], cj[tri[k]], w[k]);
    ash__mix_respond(s, &s->g.buf[s->cur ^ 1], &mx, n, th - gap, bd, f, J);
    if (bd->dynamic) ash__body_apply(bd, f, J);
    s->stats.contacts++;
    return 1;
}

static void ash__feature_world(const double R[9], const double pos[3], const double *lf, double f[3], double n[3])
{
    ash__mat_vec(R, lf, f);
    f[0] += pos[0]; f[1] += pos[1]; f[2] += pos[2];
    if (n) ash__mat_vec(R, lf + 3, n);
}

/* Bounds of a body's feature points this sub-step. */
static void ash__feature_bounds(const ash__body *bd, double box[6])
{
    int f, m;
    for (m = 0; m < 3; m++) { box[m] = 1e300; box[3 + m] = -1e300; }
    for (f = 0; f < bd->nfeat; f++) {
        double x[3];
        ash__feature_world(bd->R, bd->b.pos, bd->feat + 6 * f, x, NULL);
        for (m = 0; m < 3; m++) { if (x[m] < box[m]) box[m] = x[m]; if (x[m] > box[3 + m]) box[3 + m] = x[m]; }
    }
}

/* Bounds of the features of every body near the sheet (for scenes with very many bodies). */
static void ash__all_feature_bounds(const ash_sheet *s, double box[6])
{
    int q, m;
    for (m = 0; m < 3; m++) { box[m] = 1e300; box[3 + m] = -1e300; }
    for (q = 0; q < s->nbodies; q++) {
        double b[6];
        if (!s->bodies[q].near || !s->bodies[q].nfeat) continue;
        ash__feature_bounds(&s->bodies[q], b);
        for (m = 0; m < 3; m++) { if (b[m] < box[m]) box[m] = b[m]; if (b[3 + m] > box[3 + m]) box[3 + m] = b[3 + m]; }
    }
}

/* The thin features of body bd against the leaves near them, in leaf order: from the leaf
   hash, or with scan set from the list of leaves that have a box, filtered once for each run
   of ASH__FEATURE_RUN consecutive features (a rim, an edge: close together) by their bounds
   into hash_items, which scan mode does not use. Both give every feature the same leaves in
   the same order (a leaf near f is binned in f's cell and meets the bounds of f's run). */
#ifndef ASH__FEATURE_SCAN
#define ASH__FEATURE_SCAN 512
#endif
enum { ASH__FEATURE_RUN = 8 };

static void ash__features_vs_sheet(ash_sheet *s, ash__body *bd, const double sheet_box[6], int scan)
{
    static const int tris[2][3] = {{0, 1, 2}, {0, 2, 3}};
    double Ra[9], th = s->desc.thickness;
    int q, q0, l, t, h, first, last, m;
    ash__quat_to_R(bd->a.q, Ra);
    for (q0 = 0; q0 < bd->nfeat; q0 += ASH__FEATURE_RUN) {
        int q1 = q0 + ASH__FEATURE_RUN < bd->nfeat ? q0 + ASH__FEATURE_RUN : bd->nfeat, nrun = 0;
        if (scan) {
            double rb[6];
            for (m = 0; m < 3; m++) { rb[m] = 1e300; rb[3 + m] = -1e300; }
            for (q = q0; q < q1; q++) {
                double f[3];
                ash__feature_world(bd->R, bd->b.pos, bd->feat + 6 * q, f, NULL);
                for (m = 0; m < 3; m++) { if (f[m] < rb[m]) rb[m] = f[m]; if (f[m] > rb[3 + m]) rb[3 + m] = f[m]; }
            }
            for (h = 0; h < s->g.nnear; h++) {
                const float *b = s->g.leaf_box + 6 * s->g.near_leaf[h];
                for (m = 0; m < 3 && b[m] - th <= rb[3 + m] && b[3 + m] + th >= rb[m]; m++) continue;
                if (m == 3) s->g.hash_items[nrun++] = s->g.near_leaf[h];
            }
        }
        for (q = q0; q < q1; q++) {
            double f[3], nf[3], f0[3];
            ash__feature_world(bd->R, bd->b.pos, bd->feat + 6 * q, f, nf);
            if (!ash__box_has(sheet_box, f, th)) continue;
            ash__feature_world(Ra, bd->a.pos, bd->feat + 6 * q, f0, NULL);
            if (scan) { first = 0; last = nrun; }
            else if (!ash__hash_query(&s->g, f, &first, &last)) continue;
            for (h = first; h < last; h++) {
                double P[4][6], P0[4][6];
                int ci[4], cj[4], k;
                l = s->g.hash_items[h];
                if (!ash__leaf_near(s, l, f, th)) continue;
                s->stats.collision_tests++;
                ash__leaf_corners(s, &s->g.buf[s->cur ^ 1], l, P, ci, cj);
                for (k = 0; k < 4; k++) ash__state_at(s, &s->g.buf[s->cur], ci[k], cj[k], P0[k]);
                for (t = 0; t < 2; t++)
                    if (ash__feature_triangle(s, bd, f, f0, nf, P, P0, ci, cj, tris[t])) break;
            }
        }
    }
}

/* --- thin shapes' axes against the sheet's edges --- */

/* Closest points of segments p0-p1 and q0-q1: parameters *sp, *tq in [0, 1] (Ericson, Real-Time
   Collision Detection, 5.1.9); returns the squared distance. */
static double ash__segment_closest(const double p0[3], const double p1[3], const double q0[3], const double q1[3],
                                   double *sp, double *tq)
{
    double d1[3], d2[3], r[3], a, e, f, c, b, den, sc, tc, u[3];
    int k;
    for (k = 0; k < 3; k++) { d1[k] = p1[k] - p0[k]; d2[k] = q1[k] - q0[k]; r[k] = p0[k] - q0[k]; }
    a = ash__dot(d1, d1); e = ash__dot(d2, d2); f = ash__dot(d2, r);
    if (a <= 1e-300 && e <= 1e-300) { sc = tc = 0; }
    else if (a <= 1e-300) { sc = 0; tc = f / e; tc = tc < 0 ? 0 : tc > 1 ? 1 : tc; }
    else {
        c = ash__dot(d1, r);
        if (e <= 1e-300) { tc = 0; sc = -c / a; sc = sc < 0 ? 0 : sc > 1 ? 1 : sc; }
        else {
            b = ash__dot(d1, d2);
            den = a * e - b * b;
            sc = den > 0 ? (b * f - c * e) / den : 0;
            sc = sc < 0 ? 0 : sc > 1 ? 1 : sc;
            tc = (b * sc + f) / e;
            if (tc < 0) { tc = 0; sc = -c / a; sc = sc < 0 ? 0 : sc > 1 ? 1 : sc; }
            else if (tc > 1) { tc = 1; sc = (b - c) / a; sc = sc < 0 ? 0 : sc > 1 ? 1 : sc; }
        }
    }
    *sp = sc; *tq = tc;
    for (k = 0; k < 3; k++) u[k] = p0[k] + sc * d1[k] - q0[k] - tc * d2[k];
    return ash__dot(u, u);
}

/* The axis of a cylinder or capsule shape in the world at the body's end (R, pos) or start
   pose: the segment between its cap centres. */
static void ash__shape_axis(const ash__shape *sh, const double R[9], const double pos[3], double a[3], double b[3])
{
    double zc[3], ax[3];
    int k;
    for (k = 0; k < 3; k++) zc[k] = sh->R[3 * k + 2] * sh->hh; /* the shape's z axis in the body frame */
    ash__mat_vec(R, sh->c, a);
    ash__mat_vec(R, zc, ax);
    for (k = 0; k < 3; k++) { a[k] += pos[k]; b[k] = a[k] + ax[k]; a[k] -= ax[k]; }
}

/* One edge of a leaf (corners e0, e1 of P at the end, P0 at the start; lattice ci, cj) against
   the axis a-b of a round shape of radius r (a0-b0 at the start). An edge closer to the axis
   than r + thickness, or across it from where it was, moves out along the direction from the
   axis to the edge at the start (the side it came from), with the body's friction: the masses
   of a sheet can pass either side of a thin pole while the edge between them may not. A
   cylinder's flat caps are the point test's and the rim features': an edge whose nearest axis
   point is a cap centre is left to them. Returns 1 if it responded. */
static int ash__edge_vs_axis(ash_sheet *s, ash__body *bd, double radius, int ends, const double a[3], const double b[3],
                             const double a0[3], const double b0[3], double P[4][6], double P0[4][6], const int ci[4],
                             const int cj[4], int e0, int e1)
{
    double th = s->desc.thickness, reach = radius + th, sp, tq, sp0, tq0, d2, d20, ce[3], ca[3], n[3], nl, gap, J[3];
    int k;
    ash__mix mx;
    d2 = ash__segment_closest(P[e0], P[e1], a, b, &sp, &tq);
    if (d2 >= reach * reach) return 0;
    if (!ends && (tq <= 0 || tq >= 1)) return 0;
    d20 = ash__segment_closest(P0[e0], P0[e1], a0, b0, &sp0, &tq0);
    for (k = 0; k < 3; k++) {
        n[k] = P0[e0][k] + sp0 * (P0[e1][k] - P0[e0][k]) - (a0[k] + tq0 * (b0[k] - a0[k]));
        ce[k] = P[e0][k] + sp * (P[e1][k] - P[e0][k]);
        ca[k] = a[k] + tq * (b[k] - a[k]);
    }
    nl = sqrt(ash__dot(n, n));
    if (!(nl > 1e-12)) { /* touching the axis at the start: the side it is on now */
        for (k = 0; k < 3; k++) n[k] = ce[k] - ca[k];
        nl = sqrt(ash__dot(n, n));
        if (!(nl > 1e-12)) return 0;
    }
    for (k = 0; k < 3; k++) n[k] /= nl;
    gap = (ce[0] - ca[0]) * n[0] + (ce[1] - ca[1]) * n[1] + (ce[2] - ca[2]) * n[2];
    if (gap >= reach && d2 >= reach * reach) return 0;
    if (d20 < 0.25 * reach * reach && gap >= 0 && d2 >= d20) return 0; /* already inside at the start, and not going in further: the point test's */
    mx.n = 0;
    ash__mix_add(s, &mx, ci[e0], cj[e0], 1.0 - sp);
    ash__mix_add(s, &mx, ci[e1], cj[e1], sp);
    ash__mix_respond(s, &s->g.buf[s->cur ^ 1], &mx, n, reach - gap, bd, ca, J);
    if (bd->dynamic) ash__body_apply(bd, ca, J);
    s->stats.contacts++;
    return 1;
}

/* Where the line a + u (b - a) meets the plane of triangle p, q, r: u and the barycentric
   weights w; returns 1 if it meets the triangle itself (w all >= 0), 0 if outside, -1 if
   parallel. */
static int ash__line_triangle(const double a[3], const double b[3], const double *p, const double *q, const double *r,
                              double *u, double w[3])
{
    double e1[3], e2[3], d[3], h[3], sv[3], qv[3], det;
    int k;
    for (k = 0; k < 3; k++) { e1[k] = q[k] - p[k]; e2[k] = r[k] - p[k]; d[k] = b[k] - a[k]; sv[k] = a[k] - p[k]; }
    ash__cross(d, e2, h);
    det = ash__dot(e1, h);
    if (!(fabs(det) > 1e-300)) return -1;
    w[1] = ash__dot(sv, h) / det;
    ash__cross(sv, e1, qv);
    w[2] = ash__dot(d, qv) / det;
    w[0] = 1 - w[1] - w[2];
    *u = ash__dot(e2, qv) / det;
    return w[0] >= 0 && w[1] >= 0 && w[2] >= 0;
}

/* The ends of a round shape's axis a-b (a0-b0 at the start) against one leaf triangle: a
   triangle the axis pierces at the end (0 <= u <= 1) whose plane met the axis line beyond an
   end at the start (u0 > 1 or u0 < 0) was crossed by that end in this sub-step, whatever the
   triangle's tilt (the feature test projects along the triangle's normal, and a steep
   triangle's projection of a tip can fall outside it): it goes back over that end to the
   thickness, along the axis. A triangle that reached the axis from the side is the edge
   test's. */
static int ash__tip_vs_triangle(ash_sheet *s, ash__body *bd, const double a[3], const double b[3], const double a0[3],
                                const double b0[3], double P[4][6], double P0[4][6], const int ci[4], const int cj[4],
                                const int tri[3])
{
    double u, u0, w[3], w0[3], len, ax[3], J[3], depth;
    ash__mix mx;
    int k, start;
    if (ash__line_triangle(a, b, P[tri[0]], P[tri[1]], P[tri[2]], &u, w) != 1 || u < 0 || u > 1) return 0;
    start = ash__line_triangle(a0, b0, P0[tri[0]], P0[tri[1]], P0[tri[2]], &u0, w0);
    if (start < 0 || (u0 >= 0 && u0 <= 1)) return 0;
    for (k = 0; k < 3; k++) ax[k] = b[k] - a[k];
    len = ash__norm(ax);
    if (!(len > 0)) return 0;
    for (k = 0; k < 3; k++) ax[k] /= len;
    if (u0 > 1) {
        depth = (1 - u) * len + s->desc.thickness;
    } else {
        depth = u * len + s->desc.thickness;
        for (k = 0; k < 3; k++) ax[k] = -ax[k];
    }
    mx.n = 0;
    for (k = 0; k < 3; k++) ash__mix_add(s, &mx, ci[tri[k]], cj[tri[k]], w[k]);
    ash__mix_respond(s, &s->g.buf[s->cur ^ 1], &mx, ax, depth, bd, u0 > 1 ? b : a, J);
    if (bd->dynamic) ash__body_apply(bd, u0 > 1 ? b : a, J);
    s->stats.contacts++;
    return 1;
}

/* The thin segments of a shape in the world at pose (R, pos): a cylinder's or capsule's axis
   (its radius in *radius; *ends 1 for a capsule, whose ends are round), or a box's 12 edges
   (radius 0, ends 1: its corners); returns how many (at most 12). */
static int ash__shape_segments(const ash__shape *sh, const double R[9], const double pos[3], double seg[12][6],
                               double *radius, int *ends)
{
    double loc[12 * 6];
    int n, k, m, c;
    if (sh->type == ASH_SHAPE_CYLINDER || sh->type == ASH_SHAPE_CAPSULE) {
        ash__shape_axis(sh, R, pos, seg[0], seg[0] + 3);
        *radius = sh->r;
        *ends = sh->type == ASH_SHAPE_CAPSULE;
        return 1;
    }
    if (sh->type != ASH_SHAPE_BOX) return 0;
    *radius = 0;
    *ends = 1;
    n = ash__box_edges(sh, loc, 12);
    for (k = 0; k < n; k++)
        for (m = 0; m < 2; m++) { /* shape frame -> body frame -> world */
            double bf[3], w[3];
            ash__mat_vec(sh->R, loc + 6 * k + 3 * m, bf);
            for (c = 0; c < 3; c++) bf[c] += sh->c[c];
            ash__mat_vec(R, bf, w);
            for (c = 0; c < 3; c++) seg[k][3 * m + c] = w[c] + pos[c];
        }
    return n;
}

/* The thin segments of body bd's shapes (round shapes' axes, box edges) against the edges of
   the leaves near them, and the round shapes' axis ends against the leaves' triangles. */
static void ash__axes_vs_sheet(ash_sheet *s, ash__body *bd)
{
    /* a leaf's four sides and the diagonal its triangles share */
    static const int edges[5][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 2}};
    static const int tris[2][3] = {{0, 1, 2}, {0, 2, 3}};
    double Ra[9], th = s->desc.thickness;
    int q, h, e, m, g;
    ash__quat_to_R(bd->a.q, Ra);
    for (q = 0; q < bd->nshapes; q++) {
        const ash__shape *sh = &bd->shapes[q];
        double seg[12][6], seg0[12][6], radius, sbox[6];
        int nseg, ends;
        nseg = ash__shape_segments(sh, bd->R, bd->b.pos, seg, &radius, &ends);
        if (nseg == 0) continue;
        ash__shape_segments(sh, Ra, bd->a.pos, seg0, &radius, &ends);
        for (m = 0; m < 3; m++) { sbox[m] = sh->box[m] - radius - th; sbox[3 + m] = sh->box[3 + m] + radius + th; }
        for (h = 0; h < s->g.nnear; h++) {
            int l = s->g.near_leaf[h], ci[4], cj[4], k, loaded = 0;
            const float *lb = s->g.leaf_box + 6 * l;
            double P[4][6], P0[4][6];
            for (m = 0; m < 3 && lb[m] <= sbox[3 + m] && lb[3 + m] >= sbox[m]; m++) continue;
            if (m < 3) continue;
            for (g = 0; g < nseg; g++) {
                const double *a = seg[g], *b = seg[g] + 3;
                double reach = radius + th;
                for (m = 0; m < 3; m++) /* the segment's box against the leaf's */
                    if (lb[m] > (a[m] > b[m] ? a[m] : b[m]) + reach || lb[3 + m] < (a[m] < b[m] ? a[m] : b[m]) - reach) break;
                if (m < 3) continue;
                if (!loaded) {
                    s->stats.collision_tests++;
                    ash__leaf_corners(s, &s->g.buf[s->cur ^ 1], l, P, ci, cj);
                    for (k = 0; k < 4; k++) ash__state_at(s, &s->g.buf[s->cur], ci[k], cj[k], P0[k]);
                    loaded = 1;
                }
                for (e = 0; e < 5; e++)
                    if (ash__edge_vs_axis(s, bd, radius, ends, a, b, seg0[g], seg0[g] + 3, P, P0, ci, cj, edges[e][0], edges[e][1]))
                        ash__leaf_corners(s, &s->g.buf[s->cur ^ 1], l, P, ci, cj); /* the corners moved */
                if (sh->type == ASH_SHAPE_BOX) continue; /* its corners are features */
                for (e = 0; e < 2; e++)
                    if (ash__tip_vs_triangle(s, bd, a, b, seg0[g], seg0[g] + 3, P, P0, ci, cj, tris[e]))
                        ash__leaf_corners(s, &s->g.buf[s->cur ^ 1], l, P, ci, cj);
            }
        }
    }
}

static void ash__sheet_box(const ash_sheet *s, const ash__buf *b, const int32_t *list, int n, double box[6])
{
    int k, m;
    for (m = 0; m < 3; m++) { box[m] = 1e300; box[3 + m] = -1e300; }
    for (k = 0; k < n; k++) {
        size_t i = (size_t)list[k];
        double x[3];
        x[0] = b->x[i]; x[1] = b->y[i]; x[2] = b->z[i];
        for (m = 0; m < 3; m++) { if (x[m] < box[m]) box[m] = x[m]; if (x[m] > box[3 + m]) box[3 + m] = x[m]; }
    }
    (void)s;
}

/* The collision phase of a sub-step: bodies move to the end of the sub-step, then the masses in
   list (already advanced into the next buffer) are tested and answered. */
static void ash__collide(ash_sheet *s, const int32_t *list, int n, double t, double dtf)
{
    ash__buf *b = &s->g.buf[s->cur ^ 1];
    double box[6], th = s->desc.thickness;
    int k, q, any_feat = 0, nfeat = 0, scan;
    if (s->nbodies == 0) return; /* a scene without obstacles pays nothing here */
    ash__sheet_box(s, b, list, n, box);
    for (q = 0; q < s->nbodies; q++) {
        ash__body *bd = &s->bodies[q];
        ash__body_advance(s, bd, t, dtf);
        bd->near = ash__box_overlap(bd->box, box, th);
        bd->ma = bd->mm = 0;
        if (bd->near && bd->nfeat) any_feat = 1;
        if (bd->near && bd->dynamic)
            for (k = 0; k < n; k++) ash__point_vs_body(s, b, (size_t)list[k], bd, 0);
    }
    for (k = 0; k < n; k++) {
        size_t i = (size_t)list[k];
        if (s->g.flags[i] & ASH__FLAG_CLAMPED) continue;
        for (q = 0; q < s->nbodies; q++)
            if (s->bodies[q].near) ash__point_vs_body(s, b, i, &s->bodies[q], 1);
    }
    if (!any_feat) return;
    /* up to a few hundred features (poles, boxes) go down the filtered list of near leaves;
       more through the hash: on poles_cloth (56 features) the list takes the collision phase
       from 40 % to 29 % of the step, on cup_cloth (718) both cost the same */
    for (q = 0; q < s->nbodies; q++) if (s->bodies[q].near) nfeat += s->bodies[q].nfeat;
    scan = nfeat <= s->feature_scan;
    ash__leaf_boxes(s, b, th, ASH_MAX_LEVEL + 1, !scan);
    for (q = 0; q < s->nbodies; q++)
        if (s->bodies[q].near && s->bodies[q].nfeat) {
            ash__features_vs_sheet(s, &s->bodies[q], box, scan);
            ash__axes_vs_sheet(s, &s->bodies[q]);
        }
}

/* Contact-driven refinement: active corners (below max_level) of leaf cells within the feature
   distance of a thin feature become split candidates. */
static int ash__feature_candidates(ash_sheet *s, int nc)
{
    int q, l, f, k;
    if (!(s->feature_distance > 0) || s->nbodies == 0) {
        for (k = 0; k < nc; k++) s->g.mark[s->g.work[k]] = 0;
        return nc;
    }
    /* only leaves that can still be refined: a sheet refined through near a feature pays nothing */
    ash__leaf_boxes(s, &s->g.buf[s->cur ^ 1], s->feature_distance, s->desc.max_level, 1);
    for (q = 0; q < s->nbodies; q++) {
        ash__body *bd = &s->bodies[q];
        if (!bd->near) continue;
        for (f = 0; f < bd->nfeat; f++) {
            double x[3];
            int h, first, last;
            ash__feature_world(bd->R, bd->b.pos, bd->feat + 6 * f, x, NULL);
            if (!ash__hash_query(&s->g, x, &first, &last)) continue;
            for (h = first; h < last; h++) {
                const int32_t *lf;
                int ci[4], cj[4];
                l = s->g.hash_items[h];
                lf = s->g.leaf + 3 * l;
                if (lf[2] >= s->desc.max_level || !ash__leaf_near(s, l, x, s->feature_distance)) continue;
                ash__cell_corners(lf[0], lf[1], 1 << (s->g.room - lf[2]), ci, cj);
                for (k = 0; k < 4; k++) {
                    size_t idx = ash__idx(&s->g, ci[k], cj[k]);
                    if (!ash__active(&s->g, idx) || s->g.level[idx] >= s->desc.max_level || s->g.mark[idx]) continue;
                    s->g.mark[idx] = 1;
                    s->g.work[nc++] = (int32_t)idx;
                }
            }
        }
    }
    return nc;
}

static void ash__bodies_commit(ash_sheet *s)
{
    int q;
    for (q = 0; q < s->nbodies; q++) s->bodies[q].a = s->bodies[q].b;
}
static void ash__bodies_snapshot(ash_sheet *s, int restore)
{
    int q;
    for (q = 0; q < s->nbodies; q++) {
        ash__body *b = &s->bodies[q];
        if (restore) { b->a = b->b = b->snap; ash__body_pose(b, &b->a); }
        else b->snap = b->a;
    }
}

/* --- bodies: creation and queries --- */

ASHDEF ash_body_desc ash_body_desc_default(void)
{
    ash_body_desc d;
    memset(&d, 0, sizeof d);
    d.orientation[0] = 1;
    d.friction_static = 0.5;
    d.friction_kinetic = 0.4;
    return d;
}

static int ash__rotation_is_zero(const double R[9])
{
    int k;
    for (k = 0; k < 9; k++) if (R[k] != 0) return 0;
    return 1;
}

#define ASH__MEMBER(type, m, n, lo, hi, unit) {#m, offsetof(type, m), n, lo, hi, unit}
static const ash_member ash__body_members[] = {
    ASH__MEMBER(ash_body_desc, position, 3, -HUGE_VAL, HUGE_VAL, "m"),
    ASH__MEMBER(ash_body_desc, orientation, 4, -HUGE_VAL, HUGE_VAL, ""),
    ASH__MEMBER(ash_body_desc, velocity, 3, -HUGE_VAL, HUGE_VAL, "m/s"),
    ASH__MEMBER(ash_body_desc, angular_velocity, 3, -HUGE_VAL, HUGE_VAL, "rad/s"),
    ASH__MEMBER(ash_body_desc, mass, 1, 0, HUGE_VAL, "kg"),
    ASH__MEMBER(ash_body_desc, inertia, 3, 0, HUGE_VAL, "kg m^2"),
    ASH__MEMBER(ash_body_desc, friction_static, 1, 0, HUGE_VAL, ""),
    ASH__MEMBER(ash_body_desc, friction_kinetic, 1, 0, HUGE_VAL, ""),
    ASH__MEMBER(ash_body_desc, restitution, 1, 0, 1, ""),
};
static const ash_member ash__shape_members[] = {
    ASH__MEMBER(ash_shape, center, 3, -HUGE_VAL, HUGE_VAL, "m"),
    ASH__MEMBER(ash_shape, rotation, 9, -HUGE_VAL, HUGE_VAL, ""),
    ASH__MEMBER(ash_shape, radius, 1, 0, HUGE_VAL, "m"),
    ASH__MEMBER(ash_shape, half_extents, 3, 0, HUGE_VAL, "m"),
    ASH__MEMBER(ash_shape, half_height, 1, 0, HUGE_VAL, "m"),
};
#define ASH__NMEMBERS(t) ((int)(sizeof t / sizeof t[0]))

ASHDEF const ash_member *ash_body_member_at(int i)
{
    return i >= 0 && i < ASH__NMEMBERS(ash__body_members) ? &ash__body_members[i] : NULL;
}
ASHDEF const ash_member *ash_shape_member_at(int i)
{
    return i >= 0 && i < ASH__NMEMBERS(ash__shape_members) ? &ash__shape_members[i] : NULL;
}

/* Checks every component of every row of table t on the struct at obj; msg names the first
   one that fails ("desc.shapes[2].radius must be >= 0 m (got -1)"). */
static ash_result ash__check_members(const ash_member *t, int n, const void *obj, const char *prefix, char *msg, size_t cap)
{
    int r, k;
    for (r = 0; r < n; r++) {
        const double *v = (const double *)(const void *)((const char *)obj + t[r].offset);
        for (k = 0; k < t[r].count; k++) {
            char label[96];
            const char *unit = t[r].unit[0] ? " " : "";
            if (t[r].count > 1) snprintf(label, sizeof label, "%s%s[%d]", prefix, t[r].name, k);
            else snprintf(label, sizeof label, "%s%s", prefix, t[r].name);
            if (!ash__finite(v[k])) return ash__say(msg, cap, ASH_ERR_NOT_FINITE, "%s must be finite (got %g)", label, v[k]);
            if (v[k] < t[r].lo) return ash__say(msg, cap, ASH_ERR_RANGE, "%s must be >= %g%s%s (got %g)", label, t[r].lo, unit, t[r].unit, v[k]);
            if (v[k] > t[r].hi) return ash__say(msg, cap, ASH_ERR_RANGE, "%s must be <= %g%s%s (got %g)", label, t[r].hi, unit, t[r].unit, v[k]);
        }
    }
    return ASH_OK;
}

static ash_result ash__check_shape(const ash_shape *sh, int i, char *msg, size_t cap)
{
    char prefix[48];
    ash_result r;
    snprintf(prefix, sizeof prefix, "desc.shapes[%d].", i);
    r = ash__check_members(ash__shape_members, ASH__NMEMBERS(ash__shape_members), sh, prefix, msg, cap);
    if (r != ASH_OK) return r;
    if ((int)sh->type < 0 || (int)sh->type >= ASH_SHAPE_COUNT)
        return ash__say(msg, cap, ASH_ERR_RANGE, "%stype must be one of the %d ash_shape_type values (got %d)", prefix, ASH_SHAPE_COUNT, (int)sh->type);
    r = ash__shape_table[sh->type].check ? ash__shape_table[sh->type].check(sh) : ASH_OK;
    if (r == ASH_ERR_UNAVAILABLE) return ash__say(msg, cap, r, "%stype: hull shapes need ASH_USE_CCD (libccd)", prefix);
    if (r != ASH_OK) return ash__say(msg, cap, r, "%spoints, point_count, faces or face_count: %s", prefix, ash_result_string(r));
    return ASH_OK;
}

static ash_result ash__check_body(const ash_body_desc *d, char *msg, size_t cap)
{
    const double *q = d->orientation;
    double qn = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    ash_result r;
    int k;
    if (d->shape_count < 0 || d->shape_count > 100000)
        return ash__say(msg, cap, ASH_ERR_RANGE, "desc.shape_count must be 0 .. 100000 (got %d)", d->shape_count);
    if (d->shape_count > 0 && !d->shapes)
        return ash__say(msg, cap, ASH_ERR_RANGE, "desc.shapes is NULL with desc.shape_count = %d", d->shape_count);
    r = ash__check_members(ash__body_members, ASH__NMEMBERS(ash__body_members), d, "desc.", msg, cap);
    if (r != ASH_OK) return r;
    if (qn != 0 && fabs(qn - 1) > 1e-6)
        return ash__say(msg, cap, ASH_ERR_RANGE, "desc.orientation must be a unit quaternion or all zero (got |q|^2 = %g)", qn);
    if (d->friction_kinetic > d->friction_static + 1e-12)
        return ash__say(msg, cap, ASH_ERR_RANGE, "desc.friction_kinetic must be <= desc.friction_static = %g (got %g)", d->friction_static, d->friction_kinetic);
    if (d->dynamic && !(d->mass > 0))
        return ash__say(msg, cap, ASH_ERR_RANGE, "desc.mass of a dynamic body must be > 0 kg (got %g)", d->mass);
    if (d->dynamic && d->path)
        return ash__say(msg, cap, ASH_ERR_RANGE, "desc.path must be NULL for a dynamic body (it is kinematic or dynamic, not both)");
    for (k = 0; k < d->shape_count; k++) {
        r = ash__check_shape(&d->shapes[k], k, msg, cap);
        if (r != ASH_OK) return r;
    }
    return ASH_OK;
}

/* Body-frame features of every shape; with f NULL only counts them. */
static int ash__body_features(ash_sheet *s, ash__body *b, double *f, int cap)
{
    double spacing = 0.5 * (s->hx < s->hy ? s->hx : s->hy);
    int n = 0, i, k, m;
    for (i = 0; i < b->nshapes; i++) {
        const ash__shape *sh = &b->shapes[i];
        double *base = f ? f + 6 * n : NULL;
        int c = ash__shape_features(sh, spacing, base, cap - n);
        for (k = 0; base && k < c; k++) { /* shape frame -> body frame, in place */
            double p[3], nr[3];
            ash__mat_vec(sh->R, base + 6 * k, p);
            ash__mat_vec(sh->R, base + 6 * k + 3, nr);
            for (m = 0; m < 3; m++) { base[6 * k + m] = p[m] + sh->c[m]; base[6 * k + 3 + m] = nr[m]; }
        }
        n += c;
    }
    return n;
}

static void ash__body_free(const ash_allocator *al, ash__body *b)
{
    int i;
    for (i = 0; i < b->nshapes; i++) {
        ash__free(al, b->shapes[i].pts, sizeof(double) * 3 * (size_t)b->shapes[i].npts);
        ash__free(al, b->shapes[i].faces, sizeof(uint32_t) * 3 * (size_t)b->shapes[i].nfaces);
    }
    /* the sizes they were allocated with: at least one element each */
    ash__free(al, b->shapes, sizeof(ash__shape) * (size_t)(b->nshapes ? b->nshapes : 1));
    ash__free(al, b->feat, sizeof(double) * 6 * (size_t)(b->nfeat ? b->nfeat : 1));
}

static ash_result ash__copy_shapes(ash_sheet *s, ash__body *b, const ash_body_desc *d)
{
    int i, k;
    b->shapes = (ash__shape *)ash__alloc(&s->al, sizeof(ash__shape) * (size_t)(d->shape_count ? d->shape_count : 1));
    if (!b->shapes) return ASH_ERR_NOMEM;
    memset(b->shapes, 0, sizeof(ash__shape) * (size_t)(d->shape_count ? d->shape_count : 1));
    b->nshapes = d->shape_count; /* all of them, zeroed: a failure below frees what is there */
    for (i = 0; i < d->shape_count; i++) {
        const ash_shape *in = &d->shapes[i];
        ash__shape *sh = &b->shapes[i];
        sh->type = in->type; sh->r = in->radius; sh->hh = in->half_height;
        for (k = 0; k < 3; k++) { sh->c[k] = in->center[k]; sh->he[k] = in->half_extents[k]; }
        for (k = 0; k < 9; k++) sh->R[k] = ash__rotation_is_zero(in->rotation) ? (k % 4 == 0) : in->rotation[k];
        if (!ash__shape_table[in->type].owns_points) continue;
        sh->pts = (double *)ash__alloc(&s->al, sizeof(double) * 3 * (size_t)in->point_count);
        if (!sh->pts) return ASH_ERR_NOMEM;
        memcpy(sh->pts, in->points, sizeof(double) * 3 * (size_t)in->point_count);
        sh->npts = in->point_count;
        if (in->face_count > 0) {
            sh->faces = (uint32_t *)ash__alloc(&s->al, sizeof(uint32_t) * 3 * (size_t)in->face_count);
            if (!sh->faces) return ASH_ERR_NOMEM;
            memcpy(sh->faces, in->faces, sizeof(uint32_t) * 3 * (size_t)in->face_count);
            sh->nfaces = in->face_count;
        }
    }
    return ASH_OK;
}

static ash_result ash__grow_bodies(ash_sheet *s)
{
    int cap = s->bodies_cap ? 2 * s->bodies_cap : 4;
    ash__body *n;
    if (s->nbodies < s->bodies_cap) return ASH_OK;
    n = (ash__body *)ash__alloc(&s->al, sizeof(ash__body) * (size_t)cap);
    if (!n) return ASH_ERR_NOMEM;
    if (s->nbodies) memcpy(n, s->bodies, sizeof(ash__body) * (size_t)s->nbodies);
    ash__free(&s->al, s->bodies, sizeof(ash__body) * (size_t)s->bodies_cap);
    s->bodies = n;
    s->bodies_cap = cap;
    return ASH_OK;
}

ASHDEF ash_result ash_add_body(ash_sheet *s, const ash_body_desc *d, int *id)
{
    ash__body b;
    ash_result r;
    int k;
    if (!s) return ASH_ERR_NULL;
    ash__clear_error(s);
    if (!d) return ash__fail(s, ASH_ERR_NULL, "ash_add_body: desc is NULL");
    {
        char msg[160];
        r = ash__check_body(d, msg, sizeof msg);
        if (r != ASH_OK) return ash__fail(s, r, "ash_add_body: %s", msg);
    }
    r = ash__grow_bodies(s);
    if (r != ASH_OK) return ash__fail(s, r, "ash_add_body: out of memory");
    memset(&b, 0, sizeof b);
    r = ash__copy_shapes(s, &b, d);
    if (r == ASH_OK) {
        b.nfeat = ash__body_features(s, &b, NULL, 1 << 20);
        b.feat = (double *)ash__alloc(&s->al, sizeof(double) * 6 * (size_t)(b.nfeat ? b.nfeat : 1));
        if (!b.feat) r = ASH_ERR_NOMEM;
        else ash__body_features(s, &b, b.feat, b.nfeat);
    }
    if (r != ASH_OK) { ash__body_free(&s->al, &b); return ash__fail(s, r, "ash_add_body: out of memory"); }
    for (k = 0; k < 3; k++) { b.a.pos[k] = d->position[k]; b.a.vel[k] = d->velocity[k]; b.a.w[k] = d->angular_velocity[k]; b.inertia[k] = d->inertia[k]; }
    for (k = 0; k < 4; k++) b.a.q[k] = d->orientation[k];
    if (b.a.q[0] == 0 && b.a.q[1] == 0 && b.a.q[2] == 0 && b.a.q[3] == 0) b.a.q[0] = 1;
    if (d->path) d->path(d->path_user, s->time, b.a.pos, b.a.q);
    ash__quat_normalize(b.a.q);
    b.b = b.snap = b.a;
    b.dynamic = d->dynamic; b.use_gravity = d->use_gravity; b.mass = d->mass;
    b.path = d->path; b.path_user = d->path_user;
    b.mus = d->friction_static; b.muk = d->friction_kinetic; b.e = d->restitution;
    ash__body_pose(&b, &b.a);
    if (id) *id = s->nbodies;
    s->bodies[s->nbodies++] = b;
    return ASH_OK;
}

ASHDEF int ash_body_count(const ash_sheet *s) { return s ? s->nbodies : 0; }

/* "ash_set_body_pose: name[k] must be finite (got nan)" for the first bad component, or OK. */
static ash_result ash__check_finite_arg(ash_sheet *s, const char *call, const char *name, const double *v, int n)
{
    int k;
    for (k = 0; v && k < n; k++)
        if (!ash__finite(v[k])) return ash__fail(s, ASH_ERR_NOT_FINITE, "%s: %s[%d] must be finite (got %g)", call, name, k, v[k]);
    return ASH_OK;
}

ASHDEF ash_result ash_set_body_pose(ash_sheet *s, int id, const double pos[3], const double quat[4], const double vel[3],
                                    const double angvel[3])
{
    static const double zero[3] = {0, 0, 0}, identity[4] = {1, 0, 0, 0};
    const char *call = "ash_set_body_pose";
    ash__body *b;
    double q[4], qn;
    ash_result r;
    int k;
    if (!s) return ASH_ERR_NULL;
    ash__clear_error(s);
    if (!pos || !quat) return ash__fail(s, ASH_ERR_NULL, "%s: %s is NULL", call, pos ? "quat" : "pos");
    if (id < 0 || id >= s->nbodies) return ash__fail(s, ASH_ERR_RANGE, "%s: id %d is not a body (0..%d)", call, id, s->nbodies - 1);
    b = &s->bodies[id];
    if (b->path) return ash__fail(s, ASH_ERR_RANGE, "%s: body %d follows its path (desc.path); the host cannot also set it", call, id);
    if ((r = ash__check_finite_arg(s, call, "pos", pos, 3)) != ASH_OK || (r = ash__check_finite_arg(s, call, "quat", quat, 4)) != ASH_OK ||
        (r = ash__check_finite_arg(s, call, "vel", vel, 3)) != ASH_OK || (r = ash__check_finite_arg(s, call, "angvel", angvel, 3)) != ASH_OK)
        return r;
    qn = quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3];
    if (qn != 0 && fabs(qn - 1) > 1e-6)
        return ash__fail(s, ASH_ERR_RANGE, "%s: quat must be a unit quaternion or all zero (got |q|^2 = %g)", call, qn);
    for (k = 0; k < 4; k++) q[k] = qn == 0 ? identity[k] : quat[k];
    ash__quat_normalize(q);
    if (!vel) vel = zero;
    if (!angvel) angvel = zero;
    for (k = 0; k < 3; k++) { b->a.pos[k] = pos[k]; b->a.vel[k] = vel[k]; b->a.w[k] = angvel[k]; }
    for (k = 0; k < 4; k++) b->a.q[k] = q[k];
    b->b = b->snap = b->a;
    b->hosted = !b->dynamic;
    ash__body_pose(b, &b->a);
    return ASH_OK;
}

ASHDEF ash_result ash_get_body_contacts(const ash_sheet *s, int id, int *count, double impulse[3])
{
    if (!s) return ASH_ERR_NULL;
    ash__clear_error(s);
    if (id < 0 || id >= s->nbodies)
        return ash__fail((ash_sheet *)s, ASH_ERR_RANGE, "ash_get_body_contacts: id %d is not a body (0..%d)", id, s->nbodies - 1);
    if (count) *count = s->bodies[id].last_contacts;
    if (impulse) memcpy(impulse, s->bodies[id].last_impulse, sizeof s->bodies[id].last_impulse);
    return ASH_OK;
}

ASHDEF ash_result ash_remove_body(ash_sheet *s, int id)
{
    int c;
    if (!s) return ASH_ERR_NULL;
    ash__clear_error(s);
    if (id < 0 || id >= s->nbodies) return ash__fail(s, ASH_ERR_RANGE, "ash_remove_body: id %d is not a body (0..%d)", id, s->nbodies - 1);
    ash__body_free(&s->al, &s->bodies[id]);
    memmove(s->bodies + id, s->bodies + id + 1, sizeof(ash__body) * (size_t)(s->nbodies - id - 1));
    s->nbodies--;
    for (c = s->nclamps - 1; c >= 0; c--) { /* its pins let go; later bodies' pins follow the ids down */
        ash__clamp *cl = &s->clamps[c];
        if (cl->body == id) {
            s->g.flags[ash__clamp_idx(&s->g, cl)] &= (uint8_t)~ASH__FLAG_CLAMPED;
            *cl = s->clamps[--s->nclamps];
        } else if (cl->body > id) {
            cl->body--;
        }
    }
    return ASH_OK;
}

ASHDEF ash_result ash_get_body(const ash_sheet *s, int id, double pos[3], double quat[4], double vel[3], double angvel[3])
{
    const ash__bstate *st;
    int k;
    if (!s) return ASH_ERR_NULL;
    if (id < 0 || id >= s->nbodies) return ASH_ERR_RANGE;
    st = &s->bodies[id].a;
    for (k = 0; k < 3; k++) {
        if (pos) pos[k] = st->pos[k];
        if (vel) vel[k] = st->vel[k];
        if (angvel) angvel[k] = st->w[k];
    }
    if (quat) for (k = 0; k < 4; k++) quat[k] = st->q[k];
    return ASH_OK;
}

ASHDEF double ash_max_penetration(const ash_sheet *s)
{
    const ash__buf *b;
    double worst = 0, th;
    int k, q, m;
    if (!s) return 0.0;
    b = &s->g.buf[s->cur];
    th = s->desc.thickness;
    for (k = 0; k < s->level_start[ASH_MAX_LEVEL + 1]; k++) {
        size_t i = (size_t)s->g.active[k];
        double x[3], n[3];
        x[0] = b->x[i]; x[1] = b->y[i]; x[2] = b->z[i];
        for (q = 0; q < s->nbodies; q++)
            for (m = 0; m < s->bodies[q].nshapes; m++) {
                const ash__shape *sh = &s->bodies[q].shapes[m];
                double d;
                if (!ash__box_has(sh->box, x, th)) continue;
                d = ash__shape_distance(sh, x, th, n);
                if (th - d > worst && d < 1e299) worst = th - d;
            }
    }
    return worst;
}

ASHDEF ash_result ash_set_feature_refinement(ash_sheet *s, double distance)
{
    if (!s) return ASH_ERR_NULL;
    ash__clear_error(s);
    if (!ash__finite(distance)) return ash__fail(s, ASH_ERR_NOT_FINITE, "ash_set_feature_refinement: distance is not finite");
    if (distance < 0) return ash__fail(s, ASH_ERR_RANGE, "ash_set_feature_refinement: distance must be >= 0 m");
    s->feature_distance = distance;
    return ASH_OK;
}

ASHDEF int ash_body_triangles(const ash_sheet *s, int id, int segments, float *tris, int cap)
{
    ash__tri_out o;
    int k;
    if (!s || id < 0 || id >= s->nbodies) return 0;
    if (segments < 3) segments = 3;
    if (segments > 256) segments = 256;
    o.t = tris; o.n = 0; o.cap = cap;
    for (k = 0; k < s->bodies[id].nshapes; k++) {
        const ash__shape *sh = &s->bodies[id].shapes[k];
        ash__ops(sh)->emit(&o, sh, segments);
    }
    return o.n;
}

/* >>coarsen ---------------------------------------------------------------------------- */

/* Coarsening (see THE MODEL): at the end of a step, leaf patches that have stayed flat
   for coarsen_steps steps are removed. It runs after the step can no longer fail and removes
   without allocating, so it needs no undo log: a failed step never reaches it. */

/* The level a grid position is born at: the coarsest level whose lattice holds it. */
static int ash__birth_level(const ash__grid *g, size_t idx)
{
    int i, j;
    ash__ij(g, idx, &i, &j);
    return g->room - ash__lattice_shift(g, i, j);
}

/* Does q (born at lev) have a parent other than p: a point of the level-(lev-1) lattice next
   to it whose refinement to lev activated it too? */
static int ash__has_other_parent(const ash_sheet *s, size_t q, size_t p, int lev)
{
    const ash__grid *g = &s->g;
    int d, coarse = 2 << (g->room - lev);
    for (d = 0; d < ASH__DIRS; d++) {
        size_t r = (size_t)((ptrdiff_t)q + s->off[lev][d]);
        int ri, rj;
        if (r == p || !ash__active(g, r) || g->level[r] < lev) continue;
        ash__ij(g, r, &ri, &rj);
        if (ri % coarse == 0 && rj % coarse == 0) return 1;
    }
    return 0;
}

/* A patch: its centre p at level lev and the points that go with it (those no other patch
   needs). */
typedef struct ash__patch { size_t p, q[ASH__DIRS]; int lev, n; } ash__patch;

/* Fills pt for the patch of p at lev; 0 if it is not a leaf (a point that would go is refined
   further, so its own patch must go first). */
static int ash__patch_of(const ash_sheet *s, size_t p, int lev, ash__patch *pt)
{
    const ash__grid *g = &s->g;
    int d;
    pt->p = p; pt->lev = lev; pt->n = 0;
    for (d = 0; d < ASH__DIRS; d++) {
        size_t q = (size_t)((ptrdiff_t)p + s->off[lev][d]);
        if (!ash__active(g, q) || ash__has_other_parent(s, q, p, lev)) continue;
        if (g->level[q] != lev) return 0;
        pt->q[pt->n++] = q;
    }
    return 1;
}

/* Every opposite-spring angle of the patch below the unsplit tolerance: at p on its level-lev
   lattice and on the coarser one it drops to (so the split condition cannot fire there at
   once), and at its points of level lev. ct: cosines of the unsplit tolerance per level. */
static int ash__patch_flat(const ash_sheet *s, const ash__buf *b, size_t p, int lev, const double *ct)
{
    const ash__grid *g = &s->g;
    int d;
    if (ash__bent_beyond(s, b, p, lev, ct[lev]) || ash__bent_beyond(s, b, p, lev - 1, ct[lev - 1]))
        return 0;
    for (d = 0; d < ASH__DIRS; d++) {
        size_t q = (size_t)((ptrdiff_t)p + s->off[lev][d]);
        if (g->level[q] == lev && ash__bent_beyond(s, b, q, lev, ct[lev])) return 0;
    }
    return 1;
}

/* Is a point of the patch within 2 x thickness of a body? */
/* 1 if point x is nearer than margin to the surface of a body, or inside one. */
static int ash__near_bodies(const ash_sheet *s, const double x[3], double margin)
{
    int q, k;
    for (q = 0; q < s->nbodies; q++) {
        const ash__body *bd = &s->bodies[q];
        double n[3];
        if (!ash__box_has(bd->box, x, margin)) continue;
        for (k = 0; k < bd->nshapes; k++)
            if (ash__box_has(bd->shapes[k].box, x, margin) &&
                ash__shape_distance(&bd->shapes[k], x, s->desc.thickness, n) < margin)
                return 1;
    }
    return 0;
}

/* Does segment p0 p1 meet the axis-aligned box (lo xyz, hi xyz)? Slabs. */
static int ash__segment_meets_box(const double p0[3], const double p1[3], const double box[6])
{
    double t0 = 0, t1 = 1;
    int a;
    for (a = 0; a < 3; a++) {
        double d = p1[a] - p0[a], lo, hi;
        if (fabs(d) < 1e-300) {
            if (p0[a] < box[a] || p0[a] > box[3 + a]) return 0;
            continue;
        }
        lo = (box[a] - p0[a]) / d;
        hi = (box[3 + a] - p0[a]) / d;
        if (lo > hi) { double t = lo; lo = hi; hi = t; }
        if (lo > t0) t0 = lo;
        if (hi < t1) t1 = hi;
        if (t0 > t1) return 0;
    }
    return 1;
}

/* 1 if a body's feature (an edge or corner sample, ash__body_features) lies within the box of
   the patch's points grown by 2 thickness: a sheet folded over a box edge has its masses
   outside the box while the coarse triangles between them would cut the corner, so a patch in
   contact with a feature stays (the masses' own test, ash__near_bodies, cannot see that). */
static int ash__patch_over_feature(const ash_sheet *s, const ash__buf *b, const ash__patch *pt)
{
    double box[6];
    int k, q, f;
    size_t i = pt->p;
    for (k = 0; k < 3; k++) box[k] = box[3 + k] = k == 0 ? b->x[i] : k == 1 ? b->y[i] : b->z[i];
    for (k = 0; k < pt->n; k++) {
        double x[3];
        int a;
        i = pt->q[k];
        x[0] = b->x[i]; x[1] = b->y[i]; x[2] = b->z[i];
        for (a = 0; a < 3; a++) {
            if (x[a] < box[a]) box[a] = x[a];
            if (x[a] > box[3 + a]) box[3 + a] = x[a];
        }
    }
    for (k = 0; k < 3; k++) { box[k] -= 2 * s->desc.thickness; box[3 + k] += 2 * s->desc.thickness; }
    for (q = 0; q < s->nbodies; q++) {
        const ash__body *bd = &s->bodies[q];
        int sh;
        if (!ash__box_overlap(bd->box, box, 0)) continue;
        for (f = 0; f < bd->nfeat; f++) {
            double w[3];
            ash__feature_world(bd->R, bd->b.pos, bd->feat + 6 * f, w, NULL);
            if (ash__box_has(box, w, 0)) return 1;
        }
        for (sh = 0; sh < bd->nshapes; sh++) {
            const ash__shape *shp = &bd->shapes[sh];
            double seg[6 * 32];
            int ne = ash__ops(shp)->edges ? ash__ops(shp)->edges(shp, seg, 32) : 0, e, a;
            for (e = 0; e < ne; e++) {
                double p0[3], p1[3];
                ash__mat_vec(shp->wR, seg + 6 * e, p0);
                ash__mat_vec(shp->wR, seg + 6 * e + 3, p1);
                for (a = 0; a < 3; a++) { p0[a] += shp->wc[a]; p1[a] += shp->wc[a]; }
                if (ash__segment_meets_box(p0, p1, box)) return 1;
            }
        }
    }
    return 0;
}

/* 1 if a point of the patch at p (level lev) is within 2 thickness of a body. */
static int ash__patch_touches(const ash_sheet *s, const ash__buf *b, size_t p, int lev)
{
    const ash__grid *g = &s->g;
    int d;
    for (d = -1; d < ASH__DIRS; d++) {
        size_t i = d < 0 ? p : (size_t)((ptrdiff_t)p + s->off[lev][d]);
        double x[3];
        if (!ash__active(g, i)) continue;
        x[0] = b->x[i]; x[1] = b->y[i]; x[2] = b->z[i];
        if (ash__near_bodies(s, x, 2.0 * s->desc.thickness)) return 1;
    }
    return 0;
}

/* Is the patch's centre close enough to a thin feature that feature refinement would refine
   the coarse cells again: within the feature distance plus two level-(lev-1) cell diagonals? */
static int ash__patch_near_feature(const ash_sheet *s, const ash__buf *b, size_t p, int lev)
{
    double reach, x[3];
    int q, f;
    if (!(s->feature_distance > 0)) return 0;
    reach = s->feature_distance + 2.0 * sqrt(s->hx * s->hx + s->hy * s->hy) * ldexp(1.0, 1 - lev);
    x[0] = b->x[p]; x[1] = b->y[p]; x[2] = b->z[p];
    for (q = 0; q < s->nbodies; q++) {
        const ash__body *bd = &s->bodies[q];
        for (f = 0; f < bd->nfeat; f++) {
            double fx[3], d[3];
            ash__feature_world(bd->R, bd->b.pos, bd->feat + 6 * f, fx, NULL);
            d[0] = x[0] - fx[0]; d[1] = x[1] - fx[1]; d[2] = x[2] - fx[2];
            if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < reach * reach) return 1;
        }
    }
    return 0;
}

/* The thrash guard: a point refined again above the level its patch was removed to, fewer
   than coarsen_steps steps after the removal, has made a refine-coarsen-refine cycle inside the
   hysteresis window. It is counted, and the patch's window doubles (up to 2^8 times) so that
   the cycle cannot repeat at the same rate. Checked at the end of each step, so a step that
   fails and is rolled back changes nothing. */
static void ash__check_thrash(ash_sheet *s, size_t p, int lev)
{
    ash__grid *g = &s->g;
    if (!g->coarse_at[p] || lev <= g->coarse_lv[p]) return;
    if (s->stats.steps + 1 - g->coarse_at[p] < s->desc.coarsen_steps) {
        s->stats.thrash_cycles++;
        if (g->strikes[p] < 8) g->strikes[p]++;
    }
    g->coarse_at[p] = 0;
}

/* Calm steps a patch at p needs: coarsen_steps, doubled for each thrash cycle it made. */
static int ash__window(const ash_sheet *s, size_t p)
{
    long w = (long)(s->stats.budget_bound ? 1 : s->desc.coarsen_steps) << s->g.strikes[p]; /* the budget: coarsening first */
    return w > 65535 ? 65535 : (int)w;
}

/* Counts calm steps for every refined point and collects into g.work those whose patch has
   been calm for its window. A count belongs to a point at one level: a point that changed
   level since starts again. */
static int ash__count_calm(ash_sheet *s)
{
    ash__grid *g = &s->g;
    const ash__buf *b = &g->buf[s->cur];
    int k, nc = 0, n = s->level_start[ASH_MAX_LEVEL + 1];
    for (k = 0; k < n; k++) {
        size_t p = (size_t)g->active[k];
        int lev = g->level[p];
        ash__patch pt;
        if (lev <= ash__birth_level(g, p)) continue;
        if (g->calm_lv[p] != lev) {
            ash__check_thrash(s, p, lev);
            g->calm[p] = 0;
            g->calm_lv[p] = (uint8_t)lev;
        }
        if (ash__patch_of(s, p, lev, &pt) && ash__patch_flat(s, b, p, lev, s->cos_unsplit)) {
            if (g->calm[p] < 65535u) g->calm[p]++;
        } else {
            g->calm[p] = 0;
        }
        if (g->calm[p] >= ash__window(s, p)) g->work[nc++] = (int32_t)p;
    }
    return nc;
}

/* Removes the patch if the surface would move by at most maxmove at its removed points: p drops
   a level and its points become virtual. Returns 1 if removed, with the largest move in *move. */
static int ash__patch_remove(ash_sheet *s, const ash__patch *pt, double maxmove, double *move)
{
    ash__grid *g = &s->g;
    const ash__buf *b = &g->buf[s->cur];
    double worst = 0;
    int k, i, j, inside = 0;
    for (k = 0; k < pt->n; k++) g->level[pt->q[k]] = ASH__INACTIVE;
    g->level[pt->p] = (uint8_t)(pt->lev - 1);
    for (k = 0; k < pt->n && !inside; k++) {
        size_t q = pt->q[k];
        double st[6], dx, dy, dz, d;
        ash__ij(g, q, &i, &j);
        ash__state_at(s, b, i, j, st);
        dx = st[0] - b->x[q]; dy = st[1] - b->y[q]; dz = st[2] - b->z[q];
        d = sqrt(dx * dx + dy * dy + dz * dz);
        if (d > worst) worst = d;
        inside = s->desc.coarsen_in_contact && ash__near_bodies(s, st, 0.5 * s->desc.thickness);
    }
    if (!inside && s->desc.coarsen_in_contact) inside = ash__patch_over_feature(s, b, pt);
    if (inside || !(worst <= maxmove)) { /* too far from planar, or the coarse surface cuts into a body: keep it */
        for (k = 0; k < pt->n; k++) g->level[pt->q[k]] = (uint8_t)pt->lev;
        g->level[pt->p] = (uint8_t)pt->lev;
        return 0;
    }
    for (k = 0; k < pt->n; k++) {
        ash__ij(g, pt->q[k], &i, &j);
        ash__log_undo(s, i, j, (uint8_t)pt->lev); /* a step that fails after this still rolls back */
        ash__tree_remove(g, (int32_t)pt->q[k]);
    }
    ash__ij(g, pt->p, &i, &j);
    ash__log_undo(s, i, j, (uint8_t)pt->lev);
    *move = worst;
    return 1;
}

static void ash__receive(ash_sheet *s, size_t i, int *n)
{
    if (s->g.mark[i]) return;
    s->g.mark[i] = 1;
    s->g.work[(*n)++] = (int32_t)i;
}

/* Restores the linear momentum p0 the sheet had before the removals: the masses that take
   the removed points over (those they are interpolated from) and those whose mass changed share
   one velocity change, weighted by mass, the change of least kinetic energy. The removed points
   are in g.work2[0..nremoved). */
static void ash__coarsen_momentum(ash_sheet *s, const double p0[3], int nremoved)
{
    ash__grid *g = &s->g;
    ash__buf *b = &g->buf[s->cur];
    long double msum = 0;
    double p1[3], dv[3];
    int k, m, nrec = 0, n = s->level_start[ASH_MAX_LEVEL + 1];
    for (k = 0; k < nremoved; k++) {
        ash__mix mx;
        ash__mix_of(s, (size_t)g->work2[k], &mx);
        for (m = 0; m < mx.n; m++) ash__receive(s, (size_t)mx.idx[m], &nrec);
    }
    for (k = 0; k < n; k++)
        if (g->mass_old[g->active[k]] != g->mass[g->active[k]]) ash__receive(s, (size_t)g->active[k], &nrec);
    for (k = 0; k < nrec; k++) {
        size_t i = (size_t)g->work[k];
        g->mark[i] = 0;
        if (!(g->flags[i] & ASH__FLAG_CLAMPED)) msum += g->mass[i];
    }
    if (!(msum > 0)) return;
    ash_momentum(s, p1);
    for (m = 0; m < 3; m++) dv[m] = (double)(((long double)p0[m] - p1[m]) / msum);
    for (k = 0; k < nrec; k++) {
        size_t i = (size_t)g->work[k];
        if (g->flags[i] & ASH__FLAG_CLAMPED) continue;
        b->vx[i] += dv[0]; b->vy[i] += dv[1]; b->vz[i] += dv[2];
    }
}

static double ash__total_energy(const ash_sheet *s)
{
    double ke, pe, ee;
    ash_energy(s, &ke, &pe, &ee);
    return ke + pe + ee;
}

/* The look-ahead (THE MODEL, Coarsening): every active mass carried on at its velocity for
   coarsen_lookahead steps, written into the other buffer. Between steps that buffer is free:
   the next sub-step writes every active point of it before anything reads it. */
static const ash__buf *ash__lookahead(ash_sheet *s)
{
    ash__grid *g = &s->g;
    const ash__buf *a = &g->buf[s->cur];
    ash__buf *b = &g->buf[s->cur ^ 1];
    double tau = s->desc.coarsen_lookahead * s->desc.time_step;
    int k, n = s->level_start[ASH_MAX_LEVEL + 1];
    for (k = 0; k < n; k++) {
        size_t i = (size_t)g->active[k];
        b->x[i] = a->x[i] + tau * a->vx[i];
        b->y[i] = a->y[i] + tau * a->vy[i];
        b->z[i] = a->z[i] + tau * a->vz[i];
        b->vx[i] = a->vx[i]; b->vy[i] = a->vy[i]; b->vz[i] = a->vz[i];
    }
    return b;
}

/* Removes the patch of candidate p if it is still a flat leaf (earlier removals in this pass
   change its neighbourhood), would still pass the split test after the look-ahead (ahead:
   NULL without one), nothing needs it and the surface stays put; its removed points are
   appended to g.work2. */
static int ash__try_coarsen(ash_sheet *s, size_t p, const ash__buf *ahead, int *nremoved, double *move)
{
    ash__grid *g = &s->g;
    const ash__buf *b = &g->buf[s->cur];
    int lev = g->level[p], k;
    double tol = ash__level_tolerance(s, s->desc.unsplit_angle, lev), maxmove;
    ash__patch pt;
    if (tol > 90.0) tol = 90.0;
    maxmove = sin(tol * ASH__PI / 180.0) * (s->hx < s->hy ? s->hx : s->hy) * ldexp(1.0, -lev);
    if (!ash__patch_of(s, p, lev, &pt) || !ash__patch_flat(s, b, p, lev, s->cos_unsplit)) return 0;
    if (ahead && !ash__patch_flat(s, ahead, p, lev, s->cos_tol)) return 0;
    for (k = 0; k < pt.n; k++) /* a pin keeps its point; a layer near another keeps its shape */
        if (g->flags[pt.q[k]] & (ASH__FLAG_CLAMPED | ASH__FLAG_LAYERED)) return 0;
    if (g->flags[p] & ASH__FLAG_LAYERED) return 0;
    if ((g->flags[p] & ASH__FLAG_CLAMPED) || (!s->desc.coarsen_in_contact && ash__patch_touches(s, b, p, lev)) ||
        ash__patch_near_feature(s, b, p, lev))
        return 0;
    if (!ash__patch_remove(s, &pt, maxmove, move)) return 0;
    for (k = 0; k < pt.n; k++) g->work2[(*nremoved)++] = (int32_t)pt.q[k];
    g->calm[p] = 0;
    g->calm_lv[p] = (uint8_t)(lev - 1);
    g->coarse_at[p] = (int32_t)(s->stats.steps + 1);
    g->coarse_lv[p] = (uint8_t)(lev - 1);
    return 1;
}

static double ash__now(const ash_sheet *s);

/* The end-of-step coarsening pass (desc.coarsen). NOMEM (the bending pairs of the coarser set)
   leaves the caller to roll the step back: every removal is in the undo log. */
static ash_result ash__coarsen(ash_sheet *s)
{
    double t0 = ash__now(s), p0[3], e0 = 0, worst = 0;
    const ash__buf *ahead = NULL;
    int k, ncand, nremoved = 0, removed = 0;
    ncand = ash__count_calm(s);
    if (ncand > 0) {
        e0 = ash__total_energy(s);
        ash_momentum(s, p0);
        ash__save_masses(s);
        if (s->desc.coarsen_lookahead > 0) ahead = ash__lookahead(s);
    }
    for (k = 0; k < ncand; k++) {
        double move = 0;
        if (!ash__try_coarsen(s, (size_t)s->g.work[k], ahead, &nremoved, &move)) continue;
        removed++;
        if (move > worst) worst = move;
    }
    if (removed) {
        ash_result r;
        ash__rebuild_lists(s);
        ash__compute_masses(s);
        if ((r = ash__bend_update(s)) != ASH_OK) return r;
        ash__coarsen_momentum(s, p0, nremoved);
        s->stats.coarsenings += removed;
        s->stats.coarsen_energy += ash__total_energy(s) - e0;
        if (worst > s->stats.coarsen_move) s->stats.coarsen_move = worst;
    }
    s->stats.step.coarsening += ash__now(s) - t0;
    return ASH_OK;
}

/* >>implicit --------------------------------------------------------------------------- */

/* Backward Euler, linearised once per step (one Newton step, Baraff and Witkin 1998):
       J dv = b,  J = M - h D - h^2 K,  b = h (f0 + h K v0),  v1 = v0 + dv,  x1 = x0 + h v1,
   over the active masses that are not clamped (3 unknowns each), with K = df/dx and D = df/dv
   of the model's own forces at the start of the step. desc.integrator = ASH_IMPLICIT_EULER.

   How implicit steps meet the per-level sub-steps: one step T is `substeps`
   backward-Euler steps of h = T / substeps (0 means 1), each over every active point at once,
   each spring with its own level's constants (k[l], c[l], rest[l] under the paper's rule; the
   leaf spring's own rest length and dashpot under the consistent rule). Why: the paper's
   multirate sub-stepping (level l every T / 2^l) exists only to keep explicit Euler stable
   where springs are stiffer or masses lighter, and backward Euler is stable at any step, so
   implicit sub-steps per level would buy nothing but 2^l solves of a coupled system whose
   levels cannot be solved apart anyway (a border spring couples them). The explicit schemes
   are untouched beside it. After each implicit step the collision hook runs and the split
   condition is checked on every point (refinement does not know levels' due times here);
   creases are refined and the whole step is re-run from its start state (the system is
   coupled, so there is no partial re-run: stats.backups counts the re-runs).
   Contacts: a point resting on a static, kinematic or host-driven body and pushed into it is
   held by a stiff normal constraint inside the solve, with Coulomb friction from the
   constraint's impulse after it (>>implicit contacts); new contacts, dynamic bodies and the
   push-out are the collision pass's, after the solve. So a sheet rests on a ball at one solve
   per step (before, it went through it; tests/test_implicit.c).

   A spring's block, with d = unit(x_q - x_p), kt = 1 - rest / |x_q - x_p| and
       S = h^2 k (kt I + (1 - kt) d d^T) + h c d d^T
   (stiffness: longitudinal k d d^T plus the transverse k kt (I - d d^T); dashpot c d d^T).
   A compressed spring (kt < 0) would make S indefinite: we drop its transverse term (kt = 0),
   so every S is positive semi-definite and J stays definite; the same modified K is used in J
   and b, so a sheet at rest stays at rest. The position derivative of the dashpot force is
   left out (Baraff and Witkin do the same). The external force callback is explicit; drag is
   implicit. A clamped mass's dv is known (its path's position at t + h), so it moves to b.

   The consistent rule (leaf-cell springs, g->springs): a spring between ends A and B, each a
   mass or a virtual point interpolated from masses with weights w, acts through
   B = sum_j (wA_j - wB_j) e_j (the weights by which its force is scattered), so its Jacobian
   is B^T S B: J is symmetric positive definite and one solve gives dv.

   The paper's rule (per-level gather, ash__accel): row p of J is m_p (1 + h drag) dv_p + sum
   over p's level-l springs of S (dv_p - dv_q), where dv_q of a virtual q is the interpolation
   sum_j w_j dv_j of the masses it is made from.
     - Mutual springs: q is a free mass of p's level and feels the same spring back. A uniform
       sheet has only these (and springs to clamps), so there J is symmetric positive definite
       and one solve gives dv.
     - One-sided springs: q is a virtual point (no mass, it receives no force) or a mass of
       another level (it feels its own level's springs, not this one). Row p couples to q's
       masses but their rows do not couple back: J is not symmetric. Taking such an end as
       given (S on (p, p) only, J symmetric) diverges once the sheet is refined and
       h^2 k / m >> 1: masses of different levels that feel one-sided springs to each other
       are then coupled explicitly (two stiff masses each solving with the other held have an
       update eigenvalue of -1 - sqrt 2; a test shows the blow-up). So we solve J itself:
       restarted flexible GMRES to |b - J dv| <= 1e-10 |b|, right-preconditioned by the
       symmetric positive definite P that adds, for each one-sided spring, B^T S B with
       B = e_p - sum_j w_j e_j (the spring of a conservative network: row p exact, a symmetric
       reaction on the masses j). P = J on a uniform sheet. Each iteration is one solve with P
       and one product with J (J is applied from the kept blocks S, never stored); the
       iteration counts measured on refined sheets are in MODEL_NOTES.md.

   Solvers for the symmetric matrix (J or P): CHOLMOD when ASH_USE_CHOLMOD is defined (link
   -lcholmod): simplicial LL' with the AMD ordering only, so it starts no threads and calls no
   BLAS (supernodal CHOLMOD threads through OpenMP and BLAS, and its results then depend on the
   BLAS and thread count); results are bit-reproducible whatever BLAS is installed and
   OMP_NUM_THREADS / OMP_THREAD_LIMIT say. Its symbolic analysis is reused while the set of
   free masses (grid index and level) and the room are unchanged, checked exactly every step
   (so refinement, coarsening, rollback and clamp changes are all caught); stats.
   solver_analyses and solver_factorizations count both. Without ASH_USE_CHOLMOD (or when
   forced, for tests) a built-in conjugate gradient with a block-Jacobi (3 x 3) preconditioner
   from 0 (so a step depends only on the state) to a relative residual of 1e-10 as the
   solver, 0.1 as GMRES's preconditioner; its pattern builds count as analyses and its
   preconditioner set-ups as factorisations. A factorisation that meets a non-positive pivot
   or a CG that finds p'Pp <= 0 returns ASH_ERR_SOLVER ("not positive definite"), a CG or
   GMRES that does not converge ASH_ERR_SOLVER ("did not converge"); ash_step then rolls the
   sheet back exactly. */

#ifdef ASH_USE_CHOLMOD
#include <suitesparse/cholmod.h>
#endif

#define ASH__CG_TOL 1e-10
#define ASH__SUPPORT_CAP 64 /* masses a virtual end may be interpolated from (4 is usual) */

/* How one-sided springs are solved: exactly (J by GMRES, P the network; the default) or, as a
   test hook showing why not, the first plan (other end given, P alone). */
enum { ASH__BORDER_NETWORK = 0, ASH__BORDER_GIVEN = 1 };
/* Springs in the pattern: no neighbour (outside the sheet), mutual, one-sided. */
enum { ASH__SPR_NONE = 0, ASH__SPR_MUTUAL = 1, ASH__SPR_ONE_SIDED = 2 };

/* The known velocity change of a clamped mass over the step. */
typedef struct ash__imp_clamp {
    size_t idx;
    double dv[3];
} ash__imp_clamp;

/* Solver state kept in the sheet across steps (symbolic factorisation, pattern, scratch). */
typedef struct ash__implicit ash__implicit;
struct ash__implicit {
    /* the pattern's key: the free masses in grid order, their levels, the room */
    int valid, room, n;               /* n free masses (blocks), 3 n unknowns */
    int leaf;                         /* the consistent rule: terms are g->springs, J = P */
    int nterm;                        /* spring terms: 8 per mass (paper), or g->nsprings */
    int32_t *node;                    /* [n] grid index of block k */
    uint8_t *lev;                     /* [n] its level */
    uint8_t *kind;                    /* paper: [8n] ASH__SPR_* of spring (k, d) */
    int32_t *sup_off;                 /* [nterm + 1] paper: spring (k, d)'s other end; leaf: spring
                                         t's masses (its B): sup_* range */
    int32_t *sup_blk, *sup_node;      /* [nsup] block of a mass (-1: clamped), grid index */
    double *sup_w;                    /* [nsup] paper: its interpolation weight; leaf: its B entry */
    int32_t *bcolp, *brow;            /* block pattern, upper: column k's rows m <= k, sorted */
    double *diag, *pinv;              /* [9n] diagonal blocks, their inverses (CG) */
    double *rhs, *dv, *r, *z, *p, *q; /* [3n] */
    double *spr, *mm;                 /* paper: [72n] each spring's S; [n] each mass term */
    double *cont;                     /* [6n] contact constraint of block k: c, the normal, the
                                         normal velocity change it asks for, the body (c = 0:
                                         none; >>implicit contacts) */
    int nonsym;                       /* some one-sided spring ends on a free mass: J != P */
    void *mblock, *sblock, *bblock, *kblock;
    size_t mblock_size, sblock_size, bblock_size, kblock_size;
    double *kv, *kz, *kh, *kg, *kc, *ks, *kw; /* FGMRES: basis, preconditioned basis, Hessenberg,
                                                 rhs, Givens cos / sin, work */
    /* the upper triangle in compressed columns (CHOLMOD's stype = 1 layout) */
    int *colp, *rowi;
    double *val;
    size_t nnz;
    void *cblock;
    size_t cblock_size;
    ash__imp_clamp *clamp;
    int clamp_cap;
    /* test hooks: force CG, negate the mass term (an indefinite matrix), cap CG iterations,
       one-sided springs as first planned */
    int force_cg, negate_mass, cg_max_iter, border;
    int track_energy;                 /* test hook: sum the energy refinement adds into refine_energy */
    double refine_energy;             /* J: energy change of the start states at refinements */
    int cg_iterations, gmres_iterations; /* of the last step (CG: summed over its solves) */
    const struct ash__bending *bend;  /* bending pairs (J gains h^2 B Q exactly), NULL without */
    const int32_t *bend_rows;         /* the grid index of each bending row (the active list) */
    double bend_h2;                   /* h^2 of the step being solved, for ash__imp_jmul */
#ifdef ASH_USE_CHOLMOD
    cholmod_common cm;
    cholmod_factor *L;
    cholmod_dense *X, *Y, *E;         /* solve2 workspace, reused */
    int cm_started;
#endif
};

/* Records why the implicit step failed, without logging: ash_step logs the final message. */
static ash_result ash__imp_why(ash_sheet *s, ash_result r, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(s->err, sizeof s->err, fmt, ap);
    va_end(ap);
    return r;
}

static int ash__imp_use_cg(const ash__implicit *im)
{
#ifdef ASH_USE_CHOLMOD
    return im->force_cg;
#else
    (void)im;
    return 1;
#endif
}

/* The solver state, made on first use (CHOLMOD started and set to be deterministic). */
static ash__implicit *ash__implicit_get(ash_sheet *s)
{
    ash__implicit *im = s->implicit;
    if (im) return im;
    im = (ash__implicit *)ash__alloc(&s->al, sizeof *im);
    if (!im) return NULL;
    memset(im, 0, sizeof *im);
#ifdef ASH_USE_CHOLMOD
    if (!cholmod_start(&im->cm)) {
        ash__free(&s->al, im, sizeof *im);
        return NULL;
    }
    im->cm_started = 1;
    im->cm.print = 0;                         /* CHOLMOD prints to stdout otherwise */
    im->cm.supernodal = CHOLMOD_SIMPLICIAL;   /* no threads, no BLAS: bit-reproducible */
    im->cm.final_ll = 1;                      /* LL': a non-positive pivot stops it */
    im->cm.nmethods = 1;                      /* AMD only: deterministic, no METIS trial */
    im->cm.method[0].ordering = CHOLMOD_AMD;
    im->cm.postorder = 1;
    im->cm.useGPU = 0;                        /* the GPU path is supernodal only: never */
#endif
    s->implicit = im;
    return im;
}

/* Frees the pattern, the matrix and CHOLMOD's factor; the next step rebuilds them. */
static void ash__imp_drop_pattern(ash_sheet *s, ash__implicit *im)
{
    ash__free(&s->al, im->mblock, im->mblock_size);
    ash__free(&s->al, im->sblock, im->sblock_size);
    ash__free(&s->al, im->bblock, im->bblock_size);
    ash__free(&s->al, im->cblock, im->cblock_size);
    ash__free(&s->al, im->kblock, im->kblock_size);
    im->mblock = im->sblock = im->bblock = im->cblock = im->kblock = NULL;
    im->mblock_size = im->sblock_size = im->bblock_size = im->cblock_size = im->kblock_size = 0;
    im->valid = 0;
    im->n = 0;
    im->nnz = 0;
#ifdef ASH_USE_CHOLMOD
    if (im->L) cholmod_free_factor(&im->L, &im->cm);
    if (im->X) cholmod_free_dense(&im->X, &im->cm);
    if (im->Y) cholmod_free_dense(&im->Y, &im->cm);
    if (im->E) cholmod_free_dense(&im->E, &im->cm);
#endif
}

/* Test hook: solve with CG even when CHOLMOD is compiled in. */
static ash_result ash__implicit_force_cg(ash_sheet *s, int on)
{
    ash__implicit *im = ash__implicit_get(s);
    if (!im) return ASH_ERR_NOMEM;
    if (im->force_cg != (on != 0)) ash__imp_drop_pattern(s, im);
    im->force_cg = on != 0;
    return ASH_OK;
}

/* Test hooks: negate_mass makes the matrix -M + ... (indefinite); cg_max_iter > 0 caps CG;
   border_given assembles one-sided springs as first planned (unstable);
   track_energy sums the energy refinements add into im->refine_energy. */
static ash_result ash__implicit_test_hooks(ash_sheet *s, int negate_mass, int cg_max_iter, int border_given)
{
    ash__implicit *im = ash__implicit_get(s);
    int border = border_given ? ASH__BORDER_GIVEN : ASH__BORDER_NETWORK;
    if (!im) return ASH_ERR_NOMEM;
    if (im->border != border) ash__imp_drop_pattern(s, im);
    im->negate_mass = negate_mass;
    im->cg_max_iter = cg_max_iter;
    im->border = border;
    return ASH_OK;
}

/* Called from ash_destroy. */
static void ash__implicit_free(ash_sheet *s)
{
    ash__implicit *im = s->implicit;
    /* the test hooks are referenced here so no build warns that they are unused */
    (void)ash__implicit_force_cg;
    (void)ash__implicit_test_hooks;
    if (!im) return;
    ash__imp_drop_pattern(s, im);
    ash__free(&s->al, im->clamp, sizeof(ash__imp_clamp) * (size_t)im->clamp_cap);
#ifdef ASH_USE_CHOLMOD
    if (im->cm_started) cholmod_finish(&im->cm);
#endif
    ash__free(&s->al, im, sizeof *im);
    s->implicit = NULL;
}

/* >>implicit pattern */

/* Does the cached pattern belong to the current free masses? Compared exactly, in O(n), so a
   change nobody announced (a clamp made or released, a rollback) is caught as well. */
static int ash__imp_key_matches(const ash_sheet *s, const ash__implicit *im)
{
    const ash__grid *g = &s->g;
    int k, m = 0, n = s->level_start[ASH_MAX_LEVEL + 1];
    if (!im->valid || im->room != g->room) return 0;
    for (k = 0; k < n; k++) {
        int32_t i = g->active[k];
        if (g->flags[i] & ASH__FLAG_CLAMPED) continue;
        if (m >= im->n || im->node[m] != i || im->lev[m] != g->level[i]) return 0;
        m++;
    }
    return m == im->n;
}

static size_t ash__imp_round(size_t x) { return (x + 63u) & ~(size_t)63u; }

/* Allocates count arrays of the given byte sizes in one 64-byte aligned block; the start of
   array k is base + off[k]. */
static unsigned char *ash__imp_block(ash_sheet *s, const size_t *sz, size_t *off, int count, size_t *total)
{
    int k;
    *total = 0;
    for (k = 0; k < count; k++) { off[k] = *total; *total += ash__imp_round(sz[k] ? sz[k] : 1); }
    return (unsigned char *)ash__alloc(&s->al, *total);
}

/* The per-mass arrays of n free masses and nterm spring terms (the paper's rule keeps each
   spring's kind and block S, for products with J). */
static ash_result ash__imp_alloc_masses(ash_sheet *s, ash__implicit *im, int n, int nterm)
{
    size_t un = (size_t)n, sz[16], off[16], k, paper = im->leaf ? 0u : 1u;
    unsigned char *base;
    sz[0] = sizeof(int32_t) * un; sz[1] = un; sz[2] = paper * 8 * un; sz[3] = sizeof(int32_t) * ((size_t)nterm + 1);
    sz[4] = sizeof(int32_t) * (un + 1); sz[5] = sz[6] = sizeof(double) * 9 * un;
    for (k = 7; k < 13; k++) sz[k] = sizeof(double) * 3 * un;
    sz[13] = paper * sizeof(double) * 72 * un;
    sz[14] = sizeof(double) * un;
    sz[15] = sizeof(double) * 6 * un;
    base = ash__imp_block(s, sz, off, 16, &im->mblock_size);
    if (!base) return ash__imp_why(s, ASH_ERR_NOMEM, "implicit: out of memory for %d unknowns", 3 * n);
    im->mblock = base;
    im->node = (int32_t *)(void *)(base + off[0]);
    im->lev = (uint8_t *)(base + off[1]);
    im->kind = (uint8_t *)(base + off[2]);
    im->sup_off = (int32_t *)(void *)(base + off[3]);
    im->bcolp = (int32_t *)(void *)(base + off[4]);
    im->diag = (double *)(void *)(base + off[5]);
    im->pinv = (double *)(void *)(base + off[6]);
    im->rhs = (double *)(void *)(base + off[7]);
    im->dv = (double *)(void *)(base + off[8]);
    im->r = (double *)(void *)(base + off[9]);
    im->z = (double *)(void *)(base + off[10]);
    im->p = (double *)(void *)(base + off[11]);
    im->q = (double *)(void *)(base + off[12]);
    im->spr = (double *)(void *)(base + off[13]);
    im->mm = (double *)(void *)(base + off[14]);
    im->cont = (double *)(void *)(base + off[15]);
    im->n = n;
    im->nterm = nterm;
    return ASH_OK;
}

/* A list of masses and weights for ash__support: the implicit solver's ends, at most
   ASH__SUPPORT_CAP; n becomes -1 past the cap. */
typedef struct ash__imp_list { int32_t *idx; double *wt; int n; } ash__imp_list;

static void ash__imp_put(void *ctx, size_t q, double w)
{
    ash__imp_list *l = (ash__imp_list *)ctx;
    if (l->n >= 0) l->n = ash__merge_weight(l->idx, l->wt, l->n, ASH__SUPPORT_CAP, q, w);
}

/* The same, but a mass past the cap is dropped and the list kept. */
static void ash__imp_merge_into(ash__imp_list *l, size_t q, double w)
{
    int n = ash__merge_weight(l->idx, l->wt, l->n, ASH__SUPPORT_CAP, q, w);
    if (n >= 0) l->n = n;
}

/* Classifies spring (k, d) and lists the masses of its other end into idx / wt (cap entries):
   a mutual spring's end is the one free mass; a one-sided spring's end is the masses it is
   interpolated from (none with the test hook ASH__BORDER_GIVEN, but for a clamped mass, whose
   motion is known). map: grid index -> block, -1 if not a free mass. Returns the count. */
static int ash__imp_spring_end(const ash_sheet *s, const ash__implicit *im, const int32_t *map, int k, int d,
                               int32_t *idx, double *wt, uint8_t *kind)
{
    const ash__grid *g = &s->g;
    size_t q = (size_t)((ptrdiff_t)im->node[k] + s->off[im->lev[k]][d]);
    int i, j;
    ash__imp_list l;
    *kind = ASH__SPR_NONE;
    if (g->level[q] == ASH__OUTSIDE) return 0;
    if (g->level[q] == im->lev[k] && map[q] >= 0) {
        *kind = ASH__SPR_MUTUAL;
        idx[0] = (int32_t)q;
        wt[0] = 1.0;
        return 1;
    }
    *kind = ASH__SPR_ONE_SIDED;
    if (im->border == ASH__BORDER_GIVEN && !(g->flags[q] & ASH__FLAG_CLAMPED)) return 0;
    ash__ij(g, q, &i, &j);
    l.idx = idx; l.wt = wt; l.n = 0;
    ash__support(g, i, j, 1.0, ash__imp_put, &l);
    return l.n < 0 ? 0 : l.n; /* past the cap (never seen): the end is taken as given */
}

/* Leaf spring t's masses and its B = sum_j (wA_j - wB_j) e_j, from exactly the weights
   ash__spring_scatter gives its force (ash__mix_add). */
static int ash__imp_leaf_end(ash_sheet *s, int t, int32_t *idx, double *wt)
{
    const ash__spring *sp = &s->g.springs[t];
    ash__imp_list l;
    int end, e;
    l.idx = idx; l.wt = wt; l.n = 0;
    for (end = 0; end < 2; end++) {
        size_t q = (size_t)(end ? sp->b : sp->a);
        double sign = end ? -1.0 : 1.0;
        ash__mix mx;
        /* past the cap (never seen): dropped, as in the forces */
        if (ash__active(&s->g, q)) { ash__imp_merge_into(&l, q, sign); continue; }
        ash__mix_of(s, q, &mx);
        for (e = 0; e < mx.n; e++) ash__imp_merge_into(&l, (size_t)mx.idx[e], sign * mx.w[e]);
    }
    return l.n;
}

/* Term t's masses: a paper spring (k, d)'s other end, or a leaf spring's B. */
static int ash__imp_term_end(ash_sheet *s, ash__implicit *im, const int32_t *map, int t, int32_t *idx, double *wt)
{
    if (im->leaf) return ash__imp_leaf_end(s, t, idx, wt);
    return ash__imp_spring_end(s, im, map, t / ASH__DIRS, t % ASH__DIRS, idx, wt, &im->kind[t]);
}

/* Every term's masses (two passes: count, then fill the sup_* arrays). */
static ash_result ash__imp_build_ends(ash_sheet *s, ash__implicit *im, const int32_t *map)
{
    int32_t idx[ASH__SUPPORT_CAP];
    double wt[ASH__SUPPORT_CAP];
    size_t sz[3], off[3], total = 0;
    int pass, k, d, e, c, t;
    unsigned char *base;
    for (pass = 0; pass < 2; pass++) {
        total = 0;
        for (t = 0; t < im->nterm; t++) {
            c = ash__imp_term_end(s, im, map, t, idx, wt);
            if (pass == 1) {
                im->sup_off[t] = (int32_t)total;
                for (e = 0; e < c; e++) {
                    im->sup_node[total + e] = idx[e];
                    im->sup_blk[total + e] = map[idx[e]];
                    im->sup_w[total + e] = wt[e];
                }
            }
            total += (size_t)c;
        }
        if (pass == 1) break;
        if ((double)total >= 2147483647.0) return ash__imp_why(s, ASH_ERR_SIZE, "implicit: too many spring ends");
        sz[0] = sz[1] = sizeof(int32_t) * total;
        sz[2] = sizeof(double) * total;
        base = ash__imp_block(s, sz, off, 3, &im->sblock_size);
        if (!base) return ash__imp_why(s, ASH_ERR_NOMEM, "implicit: out of memory for the spring ends");
        im->sblock = base;
        im->sup_blk = (int32_t *)(void *)(base + off[0]);
        im->sup_node = (int32_t *)(void *)(base + off[1]);
        im->sup_w = (double *)(void *)(base + off[2]);
    }
    im->sup_off[im->nterm] = (int32_t)total;
    im->nonsym = 0;
    for (k = 0; k < im->n && !im->leaf; k++)
        for (d = 0; d < ASH__DIRS; d++)
            if (im->kind[8 * k + d] == ASH__SPR_ONE_SIDED)
                for (e = im->sup_off[8 * k + d]; e < im->sup_off[8 * k + d + 1]; e++)
                    if (im->sup_blk[e] >= 0) im->nonsym = 1;
    return ASH_OK;
}

/* Calls fn(ctx, a, b) for every block pair a <= b that term t writes: a mutual spring the
   pair (k, q); a one-sided one every pair of {k} and the free masses of its end; a leaf
   spring every pair of its free masses. */
typedef void (*ash__imp_pair_fn)(ash__implicit *im, void *ctx, int32_t a, int32_t b);
static void ash__imp_term_pairs(ash__implicit *im, int t, ash__imp_pair_fn fn, void *ctx)
{
    int k = t / ASH__DIRS, e0 = im->sup_off[t], e1 = im->sup_off[t + 1], e, f;
    if (im->leaf) {
        for (e = e0; e < e1; e++)
            for (f = e + 1; f < e1; f++) {
                int32_t a = im->sup_blk[e], b = im->sup_blk[f];
                if (a >= 0 && b >= 0) fn(im, ctx, a < b ? a : b, a < b ? b : a);
            }
        return;
    }
    if (im->kind[t] == ASH__SPR_MUTUAL) {
        int32_t q = im->sup_blk[e0];
        if (q < k) fn(im, ctx, q, k); /* written once, from the higher block */
        return;
    }
    for (e = e0; e < e1; e++) {
        int32_t a = im->sup_blk[e];
        if (a < 0) continue;
        fn(im, ctx, a < k ? a : k, a < k ? k : a);
        for (f = e + 1; f < e1; f++) {
            int32_t b = im->sup_blk[f];
            if (b >= 0) fn(im, ctx, a < b ? a : b, a < b ? b : a);
        }
    }
}

/* Block of the free mass at grid index idx (-1: clamped): blocks are in grid order. */
static int32_t ash__imp_block_of(const ash__implicit *im, int32_t idx)
{
    int32_t lo = 0, hi = im->n - 1;
    while (lo <= hi) {
        int32_t mid = lo + (hi - lo) / 2;
        if (im->node[mid] == idx) return mid;
        if (im->node[mid] < idx) lo = mid + 1;
        else hi = mid - 1;
    }
    return -1;
}

/* Calls fn for every block pair a < b that bending couples (each pair once, from row a). */
static void ash__imp_bend_pairs(const ash_sheet *s, ash__implicit *im, ash__imp_pair_fn fn, void *ctx)
{
    const ash__bending *bd = s->bend;
    int r;
    int32_t m;
    if (!bd) return;
    for (r = 0; r < bd->rows; r++) {
        int32_t a = ash__imp_block_of(im, s->g.active[r]);
        if (a < 0) continue;
        for (m = bd->row_start[r]; m < bd->row_start[r + 1]; m++) {
            int32_t b = ash__imp_block_of(im, bd->coef[m].col);
            if (b > a) fn(im, ctx, a, b);
        }
    }
}

static void ash__imp_count_pair(ash__implicit *im, void *ctx, int32_t a, int32_t b)
{
    (void)ctx;
    if (a != b) im->bcolp[b + 1]++;
}
static void ash__imp_fill_pair(ash__implicit *im, void *ctx, int32_t a, int32_t b)
{
    int32_t *fill = (int32_t *)ctx;
    if (a != b) im->brow[fill[b]++] = a;
}

/* Sorts column k's block rows and drops repeats; returns the kept count. */
static int ash__imp_sort_unique(int32_t *r, int n)
{
    int i, j, m = 0;
    for (i = 1; i < n; i++) {
        int32_t v = r[i];
        for (j = i; j > 0 && r[j - 1] > v; j--) r[j] = r[j - 1];
        r[j] = v;
    }
    for (i = 0; i < n; i++)
        if (m == 0 || r[m - 1] != r[i]) r[m++] = r[i];
    return m;
}

/* The block pattern (upper): off-diagonal rows of each column from every spring's pairs,
   sorted, repeats dropped, then the diagonal last. fill: scratch of n + 1 entries. */
static ash_result ash__imp_build_blocks(ash_sheet *s, ash__implicit *im, int32_t *fill)
{
    int k, t, n = im->n;
    size_t sz[1], off[1];
    int32_t total, w = 0;
    unsigned char *base;
    memset(im->bcolp, 0, sizeof(int32_t) * ((size_t)n + 1));
    for (t = 0; t < im->nterm; t++) ash__imp_term_pairs(im, t, ash__imp_count_pair, NULL);
    ash__imp_bend_pairs(s, im, ash__imp_count_pair, NULL);
    for (k = 0; k < n; k++) im->bcolp[k + 1] += im->bcolp[k] + 1; /* + 1: the diagonal */
    total = im->bcolp[n];
    sz[0] = sizeof(int32_t) * (size_t)total;
    base = ash__imp_block(s, sz, off, 1, &im->bblock_size);
    if (!base) return ash__imp_why(s, ASH_ERR_NOMEM, "implicit: out of memory for the block pattern");
    im->bblock = base;
    im->brow = (int32_t *)(void *)base;
    for (k = 0; k < n; k++) fill[k] = im->bcolp[k];
    for (t = 0; t < im->nterm; t++) ash__imp_term_pairs(im, t, ash__imp_fill_pair, fill);
    ash__imp_bend_pairs(s, im, ash__imp_fill_pair, fill);
    for (k = 0; k < n; k++) { /* compact in place: columns only shrink */
        int32_t c0 = im->bcolp[k], m = ash__imp_sort_unique(im->brow + c0, fill[k] - c0), e;
        im->bcolp[k] = w;
        for (e = 0; e < m; e++) im->brow[w++] = im->brow[c0 + e];
        im->brow[w++] = k;
    }
    im->bcolp[n] = w;
    return ASH_OK;
}

/* Column pointers and sorted row indices of the scalar upper triangle: column 3k + a holds
   the 3 rows of each off-diagonal block of block column k, then rows 3k .. 3k + a. */
static ash_result ash__imp_build_columns(ash_sheet *s, ash__implicit *im)
{
    size_t n3 = 3 * (size_t)im->n, nnz = 0, e = 0, sz[3], off[3];
    int k, a, b, r;
    unsigned char *base;
    for (k = 0; k < im->n; k++) nnz += 9 * (size_t)(im->bcolp[k + 1] - im->bcolp[k] - 1) + 6;
    if ((double)nnz >= 2147483647.0) return ash__imp_why(s, ASH_ERR_SIZE, "implicit: the matrix has too many entries");
    sz[0] = sizeof(int) * (n3 + 1);
    sz[1] = sizeof(int) * nnz;
    sz[2] = sizeof(double) * nnz;
    base = ash__imp_block(s, sz, off, 3, &im->cblock_size);
    if (!base) return ash__imp_why(s, ASH_ERR_NOMEM, "implicit: out of memory for %lu matrix entries", (unsigned long)nnz);
    im->cblock = base;
    im->colp = (int *)(void *)(base + off[0]);
    im->rowi = (int *)(void *)(base + off[1]);
    im->val = (double *)(void *)(base + off[2]);
    im->nnz = nnz;
    for (k = 0; k < im->n; k++)
        for (a = 0; a < 3; a++) {
            im->colp[3 * k + a] = (int)e;
            for (r = im->bcolp[k]; r < im->bcolp[k + 1] - 1; r++)
                for (b = 0; b < 3; b++) im->rowi[e++] = 3 * im->brow[r] + b;
            for (b = 0; b <= a; b++) im->rowi[e++] = 3 * k + b;
        }
    im->colp[n3] = (int)e;
    ASH_ASSERT(e == nnz);
    return ASH_OK;
}

/* The free masses in grid order, and map: grid index -> block (-1 elsewhere). */
static void ash__imp_list_blocks(ash_sheet *s, ash__implicit *im, int32_t *map)
{
    const ash__grid *g = &s->g;
    int k, m = 0, na = s->level_start[ASH_MAX_LEVEL + 1];
    size_t j;
    for (j = 0; j < g->nodes; j++) map[j] = -1;
    for (k = 0; k < na; k++) {
        int32_t i = g->active[k];
        if (g->flags[i] & ASH__FLAG_CLAMPED) continue;
        im->node[m] = i;
        im->lev[m] = g->level[i];
        map[i] = m++;
    }
}

/* Rebuilds the pattern for the current free masses (after refinement, a clamp change or a
   rollback). With CG this is the whole symbolic set-up and is counted as an analysis; with
   CHOLMOD the analysis is counted when CHOLMOD does it, on the first factorisation. */
static ash_result ash__imp_build_pattern(ash_sheet *s, ash__implicit *im)
{
    const ash__grid *g = &s->g;
    int k, n = 0, na = s->level_start[ASH_MAX_LEVEL + 1];
    int32_t *map;
    ash_result r;
    for (k = 0; k < na; k++)
        if (!(g->flags[g->active[k]] & ASH__FLAG_CLAMPED)) n++;
    ash__imp_drop_pattern(s, im);
    im->leaf = s->desc.rule == ASH_RULE_CONSISTENT;
    if (im->leaf) ash__ensure_springs(s);
    r = ash__imp_alloc_masses(s, im, n, im->leaf ? s->g.nsprings : ASH__DIRS * n);
    if (r != ASH_OK) return r;
    map = (int32_t *)ash__alloc(&s->al, sizeof(int32_t) * g->nodes);
    if (!map) {
        ash__imp_drop_pattern(s, im);
        return ash__imp_why(s, ASH_ERR_NOMEM, "implicit: out of memory for the block map");
    }
    ash__imp_list_blocks(s, im, map);
    r = ash__imp_build_ends(s, im, map);
    if (r == ASH_OK) r = ash__imp_build_blocks(s, im, map); /* map is free scratch by now */
    ash__free(&s->al, map, sizeof(int32_t) * g->nodes);
    if (r == ASH_OK) r = ash__imp_build_columns(s, im);
    if (r != ASH_OK) {
        ash__imp_drop_pattern(s, im);
        return r;
    }
    im->room = g->room;
    im->valid = 1;
    if (ash__imp_use_cg(im)) s->stats.solver_analyses++;
    return ASH_OK;
}

/* >>implicit assembly */

/* The known velocity change of every clamped mass: to its path's position at t + h (or its
   anchor), as ash__advance_clamps will put it. */
static ash_result ash__imp_clamp_targets(ash_sheet *s, ash__implicit *im, double t, double h)
{
    const ash__grid *g = &s->g;
    const ash__buf *a = &g->buf[s->cur];
    int c;
    if (s->nclamps > im->clamp_cap) {
        int cap = s->nclamps + 8;
        ash__imp_clamp *nc = (ash__imp_clamp *)ash__alloc(&s->al, sizeof(ash__imp_clamp) * (size_t)cap);
        if (!nc) return ash__imp_why(s, ASH_ERR_NOMEM, "implicit: out of memory for the clamps");
        ash__free(&s->al, im->clamp, sizeof(ash__imp_clamp) * (size_t)im->clamp_cap);
        im->clamp = nc;
        im->clamp_cap = cap;
    }
    ash__pin_bodies_prepare(s, t, h);
    for (c = 0; c < s->nclamps; c++) {
        size_t i = ash__clamp_idx(g, &s->clamps[c]);
        double p[3];
        ash__clamp_target(s, c, t, h, p);
        im->clamp[c].idx = i;
        im->clamp[c].dv[0] = (p[0] - a->x[i]) / h - a->vx[i];
        im->clamp[c].dv[1] = (p[1] - a->y[i]) / h - a->vy[i];
        im->clamp[c].dv[2] = (p[2] - a->z[i]) / h - a->vz[i];
    }
    return ASH_OK;
}

/* The known velocity change of clamped mass idx (listed by ash__imp_clamp_targets this step:
   a pinned point is always active, coarsening never removes it). */
static const double *ash__imp_clamp_dv(const ash_sheet *s, const ash__implicit *im, size_t idx)
{
    int c;
    for (c = 0; c < s->nclamps; c++)
        if (im->clamp[c].idx == idx) return im->clamp[c].dv;
    ASH_ASSERT(0);
    return im->clamp[0].dv;
}

/* One spring from end state p to end state q (position, velocity), constants k, c and rest:
   its block S = h^2 k (kt I + (1 - kt) d d^T) + h c d d^T, kt = max(0, 1 - rest / len) (see the
   section comment: the transverse term is dropped for a compressed spring so S stays
   semi-definite), and its right-hand-side term w = h^2 Ks (v_q - v_p). A spring of zero length
   has no direction: S = w = 0, as the force kernels skip it. */
static void ash__imp_spring_block(const double p[6], const double q[6], double k, double c, double rest,
                                  double h, double S[9], double w[3])
{
    double e[3], u[3], len2, len, kt, kh = h * h * k, ch = h * c, eu, along;
    int a, b;
    for (a = 0; a < 3; a++) e[a] = q[a] - p[a];
    len2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
    if (!(len2 > 0.0)) {
        for (a = 0; a < 9; a++) S[a] = 0;
        w[0] = w[1] = w[2] = 0;
        return;
    }
    len = sqrt(len2);
    for (a = 0; a < 3; a++) e[a] /= len;
    kt = 1.0 - rest / len;
    if (kt < 0.0) kt = 0.0;
    along = kh * (1.0 - kt) + ch;
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++) S[3 * a + b] = along * e[a] * e[b] + (a == b ? kh * kt : 0.0);
    for (a = 0; a < 3; a++) u[a] = q[3 + a] - p[3 + a];
    eu = e[0] * u[0] + e[1] * u[1] + e[2] * u[2];
    for (a = 0; a < 3; a++) w[a] = kh * (kt * u[a] + (1.0 - kt) * e[a] * eu);
}

/* The paper's level-lev spring of mass p in direction d to the neighbour state q. */
static void ash__imp_spring(const ash_sheet *s, const ash__buf *b, size_t p, int lev, int d,
                            double h, const double q[6], double S[9], double w[3])
{
    double ps[6];
    ps[0] = b->x[p]; ps[1] = b->y[p]; ps[2] = b->z[p];
    ps[3] = b->vx[p]; ps[4] = b->vy[p]; ps[5] = b->vz[p];
    ash__imp_spring_block(ps, q, s->k[lev], s->c[lev], s->rest[lev][d], h, S, w);
}

/* Adds coef S to block (a, b), a <= b: the diagonal accumulator, or the off-diagonal block
   found by binary search among column b's sorted block rows. */
static void ash__imp_add_block(ash__implicit *im, int32_t a, int32_t b, double coef, const double S[9])
{
    int32_t lo = im->bcolp[b], hi = im->bcolp[b + 1] - 1, pos;
    int r, c;
    if (a == b) {
        for (r = 0; r < 9; r++) im->diag[9 * (size_t)a + r] += coef * S[r];
        return;
    }
    while (lo < hi) { /* the last entry is the diagonal, never searched */
        int32_t mid = lo + (hi - lo) / 2;
        if (im->brow[mid] < a) lo = mid + 1;
        else hi = mid;
    }
    ASH_ASSERT(im->brow[lo] == a);
    pos = 3 * (lo - im->bcolp[b]);
    for (c = 0; c < 3; c++)
        for (r = 0; r < 3; r++) im->val[im->colp[3 * b + c] + pos + r] += coef * S[3 * r + c];
}

/* A one-sided spring's blocks in the preconditioner P: B^T S B, B = e_k - sum_j w_j e_j over
   the masses j of its other end (free ones; clamped ones are known). Only row k is the model's
   (J's row k, kept in im->spr); the other rows are P's symmetric reaction. The known velocity
   change of a clamped j enters the right-hand side of row k alone: b is J's. */
static void ash__imp_one_sided(const ash_sheet *s, ash__implicit *im, int k, int e0, int e1, const double S[9])
{
    int e, f, a;
    double *rhs = im->rhs + 3 * (size_t)k;
    for (e = e0; e <= e1; e++) { /* e == e1 stands for k itself, weight +1 */
        int32_t be = e < e1 ? im->sup_blk[e] : k;
        double we = e < e1 ? -im->sup_w[e] : 1.0;
        if (be < 0) {
            const double *cd = ash__imp_clamp_dv(s, im, (size_t)im->sup_node[e]);
            for (a = 0; a < 3; a++) rhs[a] -= we * (S[3 * a] * cd[0] + S[3 * a + 1] * cd[1] + S[3 * a + 2] * cd[2]);
            continue;
        }
        for (f = e; f <= e1; f++) {
            int32_t bf = f < e1 ? im->sup_blk[f] : k;
            double wf = f < e1 ? -im->sup_w[f] : 1.0;
            /* a pair e != f on one block (k in its own end) is the two cross terms of B^T S B */
            if (bf >= 0) ash__imp_add_block(im, be < bf ? be : bf, be < bf ? bf : be, (e != f && be == bf ? 2.0 : 1.0) * we * wf, S);
        }
    }
}

/* Row k of J and b (mass term, h f0, each spring's S and h^2 Ks (v_q - v_p)) and k's springs'
   blocks of P. O(springs of k and the masses of their ends). Returns the springs evaluated. */
static int ash__imp_assemble_mass(ash_sheet *s, ash__implicit *im, int k, double t, double h)
{
    const ash__grid *g = &s->g;
    const ash__buf *b = &g->buf[s->cur];
    size_t i = (size_t)im->node[k];
    int lev = im->lev[k], d, a, evals;
    double acc[3], m = g->mass[i], mm = m * (1.0 + h * s->desc.drag), *rhs = im->rhs + 3 * (size_t)k;
    evals = ash__accel(s, b, i, lev, t, acc);
    if (im->negate_mass) mm = -mm;
    im->mm[k] = mm;
    for (a = 0; a < 9; a += 4) im->diag[9 * (size_t)k + a] += mm;
    for (a = 0; a < 3; a++) rhs[a] += h * m * acc[a];
    for (d = 0; d < ASH__DIRS; d++) {
        double q[6], w[3], *S = im->spr + 9 * (size_t)(8 * k + d);
        int kd = 8 * k + d;
        for (a = 0; a < 9; a++) S[a] = 0.0;
        if (im->kind[kd] == ASH__SPR_NONE || !ash__neighbour(s, b, i, lev, d, q)) continue;
        ash__imp_spring(s, b, i, lev, d, h, q, S, w);
        for (a = 0; a < 3; a++) rhs[a] += w[a];
        if (im->kind[kd] == ASH__SPR_MUTUAL) {
            int32_t nb = im->sup_blk[im->sup_off[kd]];
            ash__imp_add_block(im, k, k, 1.0, S);
            if (nb < k) ash__imp_add_block(im, nb, k, -1.0, S);
        } else {
            ash__imp_one_sided(s, im, k, im->sup_off[kd], im->sup_off[kd + 1], S);
        }
    }
    return evals;
}

/* The consistent rule's mass terms: m (1 + h drag) on the diagonal, h f0 on the right (the
   leaf springs' forces, gathered by ash__spring_forces, plus gravity, drag and the external
   force). */
static void ash__imp_leaf_masses(ash_sheet *s, ash__implicit *im, double t, double h)
{
    ash__grid *g = &s->g;
    const ash__buf *b = &g->buf[s->cur];
    int k, a;
    ash__spring_forces(s, b);
    for (k = 0; k < im->n; k++) {
        size_t i = (size_t)im->node[k];
        double m = g->mass[i], mm = m * (1.0 + h * s->desc.drag), f[3], *rhs = im->rhs + 3 * (size_t)k;
        ash__consistent_force(s, b, i, t, f);
        if (im->negate_mass) mm = -mm;
        im->mm[k] = mm;
        for (a = 0; a < 9; a += 4) im->diag[9 * (size_t)k + a] += mm;
        for (a = 0; a < 3; a++) rhs[a] += h * f[a];
    }
}

/* Leaf spring t's part of J = P: B^T S B over its free masses, its h^2 Ks (v_B - v_A) term
   scattered by B, and the known velocity change of its clamped masses moved to the right. */
static void ash__imp_leaf_spring(ash_sheet *s, ash__implicit *im, int t, double h)
{
    const ash__spring *sp = &s->g.springs[t];
    const ash__buf *b = &s->g.buf[s->cur];
    int e0 = im->sup_off[t], e1 = im->sup_off[t + 1], e, f, a;
    double pa[6], pb[6], S[9], w[3], known[3] = {0, 0, 0}, Sk[3];
    ash__spring_state(s, b, (size_t)sp->a, pa);
    ash__spring_state(s, b, (size_t)sp->b, pb);
    ash__imp_spring_block(pa, pb, s->desc.stiffness, sp->damping, sp->rest, h, S, w);
    for (e = e0; e < e1; e++) {
        if (im->sup_blk[e] >= 0) continue;
        {
            const double *cd = ash__imp_clamp_dv(s, im, (size_t)im->sup_node[e]);
            for (a = 0; a < 3; a++) known[a] += im->sup_w[e] * cd[a];
        }
    }
    for (a = 0; a < 3; a++) Sk[a] = S[3 * a] * known[0] + S[3 * a + 1] * known[1] + S[3 * a + 2] * known[2];
    for (e = e0; e < e1; e++) {
        int32_t be = im->sup_blk[e];
        double we = im->sup_w[e];
        if (be < 0) continue;
        for (a = 0; a < 3; a++) im->rhs[3 * (size_t)be + a] += we * (w[a] - Sk[a]);
        for (f = e; f < e1; f++) {
            int32_t bf = im->sup_blk[f];
            if (bf >= 0) ash__imp_add_block(im, be < bf ? be : bf, be < bf ? bf : be, we * im->sup_w[f], S);
        }
    }
}

/* Bending's part of J and b: its force is -B Q x, exactly linear, so J gains h^2 B Q and b
   h^2 (-B Q v0) (its h f0 share came with the forces). In pair form, row a: h^2 sum_j q_aj on
   the diagonal, -h^2 q_aj off it, h^2 q_aj (v_j - v_a) on the right, and a clamped j's known
   dv_j moved there as + h^2 q_aj dv_j. */
static void ash__imp_bend_assemble(ash_sheet *s, ash__implicit *im, double h)
{
    const ash__bending *bd = s->bend;
    const ash__buf *b = &s->g.buf[s->cur];
    const double h2 = h * h;
    int r, c;
    int32_t m;
    im->bend = bd;
    im->bend_rows = s->g.active;
    im->bend_h2 = h2;
    for (r = 0; bd && r < bd->rows; r++) {
        size_t i = (size_t)s->g.active[r];
        int32_t a = ash__imp_block_of(im, (int32_t)i);
        double sum = 0, *rhs;
        double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        if (a < 0) continue;
        rhs = im->rhs + 3 * (size_t)a;
        for (m = bd->row_start[r]; m < bd->row_start[r + 1]; m++) {
            size_t j = (size_t)bd->coef[m].col;
            int32_t bj = ash__imp_block_of(im, (int32_t)j);
            double q = bd->coef[m].q, vj[3], vi[3];
            vj[0] = b->vx[j]; vj[1] = b->vy[j]; vj[2] = b->vz[j];
            vi[0] = b->vx[i]; vi[1] = b->vy[i]; vi[2] = b->vz[i];
            sum += q;
            for (c = 0; c < 3; c++) rhs[c] += h2 * q * (vj[c] - vi[c]);
            if (bj < 0) {
                const double *cd = ash__imp_clamp_dv(s, im, j);
                for (c = 0; c < 3; c++) rhs[c] += h2 * q * cd[c];
            } else if (bj > a) {
                ash__imp_add_block(im, a, bj, -h2 * q, I);
            }
        }
        ash__imp_add_block(im, a, a, h2 * sum, I);
    }
}

/* >>implicit contacts. Contacts inside the solve (Baraff and Witkin 1998 filter the velocity
   change of a contacting point; we give the same effect by a stiff normal spring, which keeps
   every solver's matrix as it was, symmetric and definite): a free mass within the thickness
   of a static, kinematic or host-driven body's shape at the start of the step, whose
   predicted motion (v0 + the step's explicit impulse / m) would carry it further in, gets
   J_kk += c n n^T and b_k += c ((th - d0) / h - n.(v0 - v_body)) n with c = 1000 m_k: its
   normal velocity at the end is 99.9 % of what brings it to the thickness, whatever the rest
   of the sheet pulls. Points moving away are left free (so a sheet lifts off), and tangential
   motion is free: friction and new contacts are the collision pass's, after the solve, as
   before. A dynamic body is left to the collision pass, which gives it its reaction. */
static void ash__imp_contacts(ash_sheet *s, ash__implicit *im, double h)
{
    const ash__grid *g = &s->g;
    const ash__buf *b = &g->buf[s->cur];
    const double th = s->desc.thickness;
    int k, q, e, a;
    for (k = 0; k < im->n; k++) {
        size_t i = (size_t)im->node[k];
        double x[3], v[3], best = th * (1.0 + 1e-6), n[3] = {0, 0, 0}, vb[3] = {0, 0, 0}, *ct = im->cont + 6 * (size_t)k;
        double c, vn, *rhs = im->rhs + 3 * (size_t)k;
        int body = -1;
        ct[0] = 0.0;
        if (s->nbodies == 0) continue;
        x[0] = b->x[i]; x[1] = b->y[i]; x[2] = b->z[i];
        v[0] = b->vx[i]; v[1] = b->vy[i]; v[2] = b->vz[i];
        for (q = 0; q < s->nbodies; q++) {
            const ash__body *bd = &s->bodies[q];
            if (bd->dynamic || !ash__box_has(bd->box, x, th)) continue;
            for (e = 0; e < bd->nshapes; e++) {
                double nn[3], d;
                if (!ash__box_has(bd->shapes[e].box, x, th)) continue;
                d = ash__shape_distance(&bd->shapes[e], x, th, nn);
                if (d < best) { best = d; memcpy(n, nn, sizeof n); ash__body_point_velocity(bd, x, vb); body = q; }
            }
        }
        if (!(best < th * (1.0 + 1e-6))) continue;
        vn = 0.0;
        for (a = 0; a < 3; a++) vn += n[a] * (v[a] + rhs[a] / im->mm[k] - vb[a]);
        if (!(vn < (th - best) / h)) continue; /* moving away: free */
        c = 1000.0 * im->mm[k];
        vn = 0.0;
        for (a = 0; a < 3; a++) vn += n[a] * (v[a] - vb[a]);
        ct[0] = c; ct[1] = n[0]; ct[2] = n[1]; ct[3] = n[2];
        ct[4] = (th - best) / h - vn;
        ct[5] = body;
        for (a = 0; a < 3; a++) {
            int m2;
            for (m2 = 0; m2 < 3; m2++) im->diag[9 * (size_t)k + 3 * a + m2] += c * n[a] * n[m2];
            rhs[a] += c * ct[4] * n[a];
        }
    }
}

/* Coulomb friction of the contacts held in the solve: the constraint's normal impulse
   lambda = c (asked - n.dv) bounds the tangential velocity change relative to the body, mu_s
   lambda / m to stick, else mu_k lambda / m against the slip (never reversing it). Without
   it the after-solve collision pass would see no normal approach to scale its friction by,
   and a sheet would slide off a ball it rests on. */
static void ash__imp_contact_friction(ash_sheet *s, ash__implicit *im)
{
    const ash__buf *b = &s->g.buf[s->cur];
    int k, a;
    for (k = 0; k < im->n; k++) {
        const double *ct = im->cont + 6 * (size_t)k;
        const ash__body *bd;
        double *dv = im->dv + 3 * (size_t)k, x[3], v[3], vb[3], vt[3], dn = 0, vn = 0, lam, vtl, m;
        size_t i;
        if (ct[0] == 0.0) continue;
        i = (size_t)im->node[k];
        bd = &s->bodies[(int)ct[5]];
        m = s->g.mass[i];
        x[0] = b->x[i]; x[1] = b->y[i]; x[2] = b->z[i];
        v[0] = b->vx[i] + dv[0]; v[1] = b->vy[i] + dv[1]; v[2] = b->vz[i] + dv[2];
        ash__body_point_velocity(bd, x, vb);
        for (a = 0; a < 3; a++) { dn += ct[1 + a] * dv[a]; vn += ct[1 + a] * (v[a] - vb[a]); }
        lam = ct[0] * (ct[4] - dn);
        if (!(lam > 0)) continue;
        for (a = 0; a < 3; a++) vt[a] = v[a] - vb[a] - vn * ct[1 + a];
        vtl = sqrt(vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]);
        if (!(vtl > 0)) continue;
        if (vtl <= bd->mus * lam / m) {
            for (a = 0; a < 3; a++) dv[a] -= vt[a];
        } else {
            double f = bd->muk * lam / m / vtl;
            if (f > 1) f = 1;
            for (a = 0; a < 3; a++) dv[a] -= f * vt[a];
        }
    }
}

/* The whole system: clear, accumulate every mass's rows (paper) or every mass and leaf
   spring (consistent), then store the diagonal blocks (upper part) into their columns. */
static int64_t ash__imp_assemble(ash_sheet *s, ash__implicit *im, double t, double h)
{
    int64_t evals = 0;
    int k, a, c;
    memset(im->val, 0, sizeof(double) * im->nnz);
    memset(im->diag, 0, sizeof(double) * 9 * (size_t)im->n);
    memset(im->rhs, 0, sizeof(double) * 3 * (size_t)im->n);
    if (im->leaf) {
        ash__imp_leaf_masses(s, im, t, h); /* counts its spring evaluations itself */
        ASH_ASSERT(s->g.springs_valid && s->g.nsprings == im->nterm);
        for (k = 0; k < im->nterm; k++) ash__imp_leaf_spring(s, im, k, h);
    } else {
        for (k = 0; k < im->n; k++) evals += ash__imp_assemble_mass(s, im, k, t, h);
    }
    ash__imp_bend_assemble(s, im, h);
    ash__imp_contacts(s, im, h);
    for (k = 0; k < im->n; k++) {
        int last = 3 * (im->bcolp[k + 1] - im->bcolp[k] - 1);
        for (a = 0; a < 3; a++)
            for (c = 0; c <= a; c++) im->val[im->colp[3 * k + a] + last + c] = im->diag[9 * (size_t)k + 3 * c + a];
    }
    return evals;
}

/* y += h^2 B Q x over the free blocks (a clamped column's dv is known: on the right). The
   bending rows are those of the active points; row r's block is looked up. */
static void ash__imp_bend_jmul(const ash__implicit *im, const double *x, double *y)
{
    const ash__bending *bd = im->bend;
    int r, a;
    int32_t m;
    for (r = 0; r < bd->rows; r++) {
        int32_t k;
        double *yk, sum = 0;
        for (m = bd->row_start[r]; m < bd->row_start[r + 1]; m++) sum += bd->coef[m].q;
        k = ash__imp_block_of(im, im->bend_rows[r]);
        if (k < 0) continue;
        yk = y + 3 * (size_t)k;
        for (a = 0; a < 3; a++) yk[a] += im->bend_h2 * sum * x[3 * (size_t)k + a];
        for (m = bd->row_start[r]; m < bd->row_start[r + 1]; m++) {
            int32_t j = ash__imp_block_of(im, bd->coef[m].col);
            if (j < 0) continue;
            for (a = 0; a < 3; a++) yk[a] -= im->bend_h2 * bd->coef[m].q * x[3 * (size_t)j + a];
        }
    }
}

/* y = J x, J's rows straight from the model: row k is mm_k x_k + sum over k's springs of
   S (x_k - sum_j w_j x_j), j the free masses of the spring's other end. */
static void ash__imp_jmul(const ash__implicit *im, const double *x, double *y)
{
    int k, d, e, a;
    for (k = 0; k < im->n; k++) {
        const double *xk = x + 3 * (size_t)k;
        double *yk = y + 3 * (size_t)k;
        const double *ct = im->cont + 6 * (size_t)k;
        for (a = 0; a < 3; a++) yk[a] = im->mm[k] * xk[a];
        if (ct[0] != 0.0) {
            double cn = ct[0] * (ct[1] * xk[0] + ct[2] * xk[1] + ct[3] * xk[2]);
            for (a = 0; a < 3; a++) yk[a] += cn * ct[1 + a];
        }
        for (d = 0; d < ASH__DIRS; d++) {
            int kd = 8 * k + d;
            const double *S = im->spr + 9 * (size_t)kd;
            double u[3];
            if (im->kind[kd] == ASH__SPR_NONE) continue;
            u[0] = xk[0]; u[1] = xk[1]; u[2] = xk[2];
            for (e = im->sup_off[kd]; e < im->sup_off[kd + 1]; e++) {
                int32_t j = im->sup_blk[e];
                if (j < 0) continue;
                for (a = 0; a < 3; a++) u[a] -= im->sup_w[e] * x[3 * (size_t)j + a];
            }
            for (a = 0; a < 3; a++) yk[a] += S[3 * a] * u[0] + S[3 * a + 1] * u[1] + S[3 * a + 2] * u[2];
        }
    }
    if (im->bend) ash__imp_bend_jmul(im, x, y);
}

/* >>implicit solvers */

/* The symmetric positive definite solves with P, by CHOLMOD or by PCG: prepare factorises
   (CHOLMOD, analysing first on a new pattern) or sets up the block-Jacobi preconditioner (CG);
   apply solves P z = r. */
#ifdef ASH_USE_CHOLMOD
/* Wraps the matrix and a right-hand side as CHOLMOD objects (no copies). */
static void ash__imp_wrap(ash__implicit *im, const double *r, cholmod_sparse *A, cholmod_dense *B)
{
    size_t n3 = 3 * (size_t)im->n;
    memset(A, 0, sizeof *A);
    A->nrow = A->ncol = n3;
    A->nzmax = im->nnz;
    A->p = im->colp;
    A->i = im->rowi;
    A->x = im->val;
    A->stype = 1;                  /* upper triangle stored */
    A->itype = CHOLMOD_INT;
    A->xtype = CHOLMOD_REAL;
    A->dtype = CHOLMOD_DOUBLE;
    A->sorted = 1;
    A->packed = 1;
    memset(B, 0, sizeof *B);
    B->nrow = B->d = B->nzmax = n3;
    B->ncol = 1;
    B->x = (void *)r;              /* CHOLMOD only reads B */
    B->xtype = CHOLMOD_REAL;
    B->dtype = CHOLMOD_DOUBLE;
}

static ash_result ash__imp_cholmod_status(ash_sheet *s, ash__implicit *im, const char *what)
{
    return ash__imp_why(s, im->cm.status == CHOLMOD_OUT_OF_MEMORY ? ASH_ERR_NOMEM : ASH_ERR_SOLVER,
                        "CHOLMOD %s failed (status %d)", what, im->cm.status);
}

/* Analyses once per pattern, factorises every step. */
static ash_result ash__imp_cholmod_factor(ash_sheet *s, ash__implicit *im)
{
    cholmod_sparse A;
    cholmod_dense B;
    ash__imp_wrap(im, im->rhs, &A, &B);
    if (!im->L) {
        im->L = cholmod_analyze(&A, &im->cm);
        if (!im->L) return ash__imp_cholmod_status(s, im, "analysis");
        s->stats.solver_analyses++;
    }
    cholmod_factorize(&A, im->L, &im->cm);
    s->stats.solver_factorizations++;
    /* cholmod_factorize returns TRUE for an indefinite matrix: the status and minor tell */
    if (im->cm.status == CHOLMOD_NOT_POSDEF || im->L->minor < im->L->n)
        return ash__imp_why(s, ASH_ERR_SOLVER, "the implicit matrix is not positive definite (CHOLMOD stopped at column %d of %d)",
                            (int)im->L->minor, (int)im->L->n);
    if (im->cm.status < CHOLMOD_OK) return ash__imp_cholmod_status(s, im, "factorisation");
    return ASH_OK;
}

static ash_result ash__imp_cholmod_solve(ash_sheet *s, ash__implicit *im, const double *r, double *z)
{
    cholmod_sparse A;
    cholmod_dense B;
    ash__imp_wrap(im, r, &A, &B);
    if (!cholmod_solve2(CHOLMOD_A, im->L, &B, NULL, &im->X, NULL, &im->Y, &im->E, &im->cm))
        return ash__imp_cholmod_status(s, im, "solve");
    memcpy(z, im->X->x, sizeof(double) * 3 * (size_t)im->n);
    return ASH_OK;
}
#endif

/* y = P x with P's upper triangle in compressed columns: each off-diagonal entry acts twice. */
static void ash__imp_pmul(const ash__implicit *im, const double *x, double *y)
{
    int j, e, n3 = 3 * im->n;
    for (j = 0; j < n3; j++) y[j] = 0.0;
    for (j = 0; j < n3; j++) {
        double xj = x[j], yj = 0.0;
        for (e = im->colp[j]; e < im->colp[j + 1]; e++) {
            int i = im->rowi[e];
            double a = im->val[e];
            if (i == j) yj += a * xj;
            else { y[i] += a * xj; yj += a * x[i]; }
        }
        y[j] += yj;
    }
}

static double ash__imp_dot(const double *a, const double *b, int n)
{
    double sum = 0.0;
    int k;
    for (k = 0; k < n; k++) sum += a[k] * b[k];
    return sum;
}

/* Inverse of a symmetric 3x3 block by its adjugate; 0 if the block is not positive definite
   (Sylvester's leading minors). A diagonal block of a positive definite matrix is positive
   definite, so a failure here already proves the matrix indefinite. */
static int ash__imp_invert3(const double A[9], double P[9])
{
    double c00 = A[4] * A[8] - A[5] * A[5], c01 = A[2] * A[5] - A[1] * A[8];
    double c02 = A[1] * A[5] - A[2] * A[4], c11 = A[0] * A[8] - A[2] * A[2];
    double c12 = A[1] * A[2] - A[0] * A[5], c22 = A[0] * A[4] - A[1] * A[1];
    double det = A[0] * c00 + A[1] * c01 + A[2] * c02, id;
    if (!(A[0] > 0.0) || !(c22 > 0.0) || !(det > 0.0)) return 0;
    id = 1.0 / det;
    P[0] = c00 * id; P[1] = P[3] = c01 * id; P[2] = P[6] = c02 * id;
    P[4] = c11 * id; P[5] = P[7] = c12 * id; P[8] = c22 * id;
    return 1;
}

/* z = D^-1 r with D the block diagonal of P (block-Jacobi). */
static void ash__imp_jacobi(const ash__implicit *im, const double *r, double *z)
{
    int k, a;
    for (k = 0; k < im->n; k++) {
        const double *P = im->pinv + 9 * (size_t)k, *rk = r + 3 * (size_t)k;
        for (a = 0; a < 3; a++) z[3 * (size_t)k + a] = P[3 * a] * rk[0] + P[3 * a + 1] * rk[1] + P[3 * a + 2] * rk[2];
    }
}

/* Sets up the block-Jacobi preconditioner (counted as the CG's factorisation). */
static ash_result ash__imp_cg_setup(ash_sheet *s, ash__implicit *im)
{
    int k;
    for (k = 0; k < im->n; k++)
        if (!ash__imp_invert3(im->diag + 9 * (size_t)k, im->pinv + 9 * (size_t)k))
            return ash__imp_why(s, ASH_ERR_SOLVER, "the implicit matrix is not positive definite (CG: diagonal block %d of %d)", k, im->n);
    s->stats.solver_factorizations++;
    return ASH_OK;
}

/* Block-Jacobi preconditioned CG on P x = b from x = 0 to |r| <= tol |b|. p'Pp <= 0 proves P
   is not positive definite; running out of iterations (default 2 * 3n + 100, more than exact
   arithmetic needs) is a failure too. */
static ash_result ash__imp_cg(ash_sheet *s, ash__implicit *im, const double *b, double *x, double tol)
{
    int n3 = 3 * im->n, it, j, maxit = im->cg_max_iter > 0 ? im->cg_max_iter : 2 * n3 + 100;
    double *r = im->r, *z = im->z, *p = im->p, *q = im->q;
    double bb = ash__imp_dot(b, b, n3), rz, rr = bb;
    for (j = 0; j < n3; j++) { x[j] = 0.0; r[j] = b[j]; }
    ash__imp_jacobi(im, r, z);
    memcpy(p, z, sizeof(double) * (size_t)n3);
    rz = ash__imp_dot(r, z, n3);
    for (it = 0; rr > tol * tol * bb; it++) {
        double pq, alpha, beta, rz1;
        if (it >= maxit)
            return ash__imp_why(s, ASH_ERR_SOLVER, "CG did not converge in %d iterations (residual %.3g of %.3g)", it, sqrt(rr), sqrt(bb));
        ash__imp_pmul(im, p, q);
        pq = ash__imp_dot(p, q, n3);
        if (!(pq > 0.0) || !ash__finite(pq))
            return ash__imp_why(s, ASH_ERR_SOLVER, "the implicit matrix is not positive definite (CG: p'Ap = %g at iteration %d)", pq, it);
        alpha = rz / pq;
        for (j = 0; j < n3; j++) { x[j] += alpha * p[j]; r[j] -= alpha * q[j]; }
        ash__imp_jacobi(im, r, z);
        rz1 = ash__imp_dot(r, z, n3);
        rr = ash__imp_dot(r, r, n3);
        if (!ash__finite(rz1) || !ash__finite(rr))
            return ash__imp_why(s, ASH_ERR_SOLVER, "CG produced a non-finite residual at iteration %d", it);
        beta = rz1 / rz;
        rz = rz1;
        for (j = 0; j < n3; j++) p[j] = z[j] + beta * p[j];
    }
    im->cg_iterations += it;
    return ASH_OK;
}

static ash_result ash__imp_prepare(ash_sheet *s, ash__implicit *im)
{
    im->cg_iterations = 0;
    im->gmres_iterations = 0;
#ifdef ASH_USE_CHOLMOD
    if (!im->force_cg) return ash__imp_cholmod_factor(s, im);
#endif
    return ash__imp_cg_setup(s, im);
}

static ash_result ash__imp_apply(ash_sheet *s, ash__implicit *im, const double *r, double *z, double tol)
{
#ifdef ASH_USE_CHOLMOD
    (void)tol;
    if (!im->force_cg) return ash__imp_cholmod_solve(s, im, r, z);
#endif
    return ash__imp_cg(s, im, r, z, tol);
}

/* >>implicit fgmres */

#define ASH__GMRES_RESTART 40 /* above the iterations refined sheets need (MODEL_NOTES.md) */
#define ASH__GMRES_MAX 200
#define ASH__INNER_TOL 0.1     /* PCG as GMRES's preconditioner: flexible GMRES allows it loose */

static ash_result ash__imp_gmres_alloc(ash_sheet *s, ash__implicit *im)
{
    size_t n3 = 3 * (size_t)im->n, m = ASH__GMRES_RESTART, sz[7], off[7];
    unsigned char *base;
    if (im->kblock) return ASH_OK;
    sz[0] = sizeof(double) * n3 * (m + 1); sz[1] = sizeof(double) * n3 * m;
    sz[2] = sizeof(double) * (m + 1) * m; sz[3] = sizeof(double) * (m + 1);
    sz[4] = sz[5] = sizeof(double) * m; sz[6] = sizeof(double) * n3;
    base = ash__imp_block(s, sz, off, 7, &im->kblock_size);
    if (!base) return ash__imp_why(s, ASH_ERR_NOMEM, "implicit: out of memory for GMRES");
    im->kblock = base;
    im->kv = (double *)(void *)(base + off[0]); im->kz = (double *)(void *)(base + off[1]);
    im->kh = (double *)(void *)(base + off[2]); im->kg = (double *)(void *)(base + off[3]);
    im->kc = (double *)(void *)(base + off[4]); im->ks = (double *)(void *)(base + off[5]);
    im->kw = (double *)(void *)(base + off[6]);
    return ASH_OK;
}

/* Applies the earlier Givens rotations to Hessenberg column j, then makes and applies the
   one that zeroes H[j+1][j]; updates the residual vector g. */
static void ash__imp_givens(ash__implicit *im, int j)
{
    int m = ASH__GMRES_RESTART, i;
    double *H = im->kh, a, b, rr;
#define ASH__H(r, c) H[(size_t)(r) * (size_t)m + (size_t)(c)]
    for (i = 0; i < j; i++) {
        double t = im->kc[i] * ASH__H(i, j) + im->ks[i] * ASH__H(i + 1, j);
        ASH__H(i + 1, j) = -im->ks[i] * ASH__H(i, j) + im->kc[i] * ASH__H(i + 1, j);
        ASH__H(i, j) = t;
    }
    a = ASH__H(j, j);
    b = ASH__H(j + 1, j);
    rr = sqrt(a * a + b * b);
    im->kc[j] = rr > 0 ? a / rr : 1.0;
    im->ks[j] = rr > 0 ? b / rr : 0.0;
    ASH__H(j, j) = rr;
    ASH__H(j + 1, j) = 0.0;
    im->kg[j + 1] = -im->ks[j] * im->kg[j];
    im->kg[j] = im->kc[j] * im->kg[j];
#undef ASH__H
}

/* x += Z y with H y = g (upper triangular, first `cols` columns). */
static void ash__imp_gmres_update(ash__implicit *im, int cols, double *x)
{
    int m = ASH__GMRES_RESTART, n3 = 3 * im->n, i, c, j;
    double y[ASH__GMRES_RESTART];
    memset(y, 0, sizeof y); /* back substitution reads y[c] only for c > i, set before */
    for (i = cols - 1; i >= 0; i--) {
        double t = im->kg[i];
        for (c = i + 1; c < cols; c++) t -= im->kh[(size_t)i * (size_t)m + (size_t)c] * y[c];
        y[i] = t / im->kh[(size_t)i * (size_t)m + (size_t)i];
    }
    for (c = 0; c < cols; c++)
        for (j = 0; j < n3; j++) x[j] += y[c] * im->kz[(size_t)c * (size_t)n3 + (size_t)j];
}

/* One Arnoldi step of flexible GMRES: z_j = P^-1 v_j, w = J z_j orthogonalised against
   v_0..v_j (modified Gram-Schmidt) into v_{j+1}. Flexible because P^-1 may be an inexact CG. */
static ash_result ash__imp_arnoldi(ash_sheet *s, ash__implicit *im, int j)
{
    int m = ASH__GMRES_RESTART, n3 = 3 * im->n, i, e;
    double *vj = im->kv + (size_t)j * (size_t)n3, *zj = im->kz + (size_t)j * (size_t)n3, *w = im->kv + (size_t)(j + 1) * (size_t)n3, hn;
    ash_result r = ash__imp_apply(s, im, vj, zj, ASH__INNER_TOL);
    if (r != ASH_OK) return r;
    ash__imp_jmul(im, zj, w);
    for (i = 0; i <= j; i++) {
        const double *vi = im->kv + (size_t)i * (size_t)n3;
        double hij = ash__imp_dot(w, vi, n3);
        im->kh[(size_t)i * (size_t)m + (size_t)j] = hij;
        for (e = 0; e < n3; e++) w[e] -= hij * vi[e];
    }
    hn = sqrt(ash__imp_dot(w, w, n3));
    im->kh[(size_t)(j + 1) * (size_t)m + (size_t)j] = hn;
    if (!ash__finite(hn)) return ash__imp_why(s, ASH_ERR_SOLVER, "GMRES produced a non-finite vector");
    if (hn > 0) for (e = 0; e < n3; e++) w[e] /= hn;
    return ASH_OK;
}

/* Solves J dv = b by restarted flexible GMRES right-preconditioned with P, from dv = 0 to
   |b - J dv| <= 1e-10 |b|. Used when the sheet has one-sided springs onto free masses (a
   refined sheet): there J is not symmetric and P only approximates it. */
static ash_result ash__imp_gmres(ash_sheet *s, ash__implicit *im)
{
    int n3 = 3 * im->n, total = 0, j, e;
    double bn = sqrt(ash__imp_dot(im->rhs, im->rhs, n3)), rn;
    ash_result r = ash__imp_gmres_alloc(s, im);
    if (r != ASH_OK) return r;
    memset(im->dv, 0, sizeof(double) * (size_t)n3);
    for (;;) {
        ash__imp_jmul(im, im->dv, im->kw); /* residual of the current iterate */
        for (e = 0; e < n3; e++) im->kv[e] = im->rhs[e] - im->kw[e];
        rn = sqrt(ash__imp_dot(im->kv, im->kv, n3));
        if (rn <= ASH__CG_TOL * bn) return ASH_OK;
        if (total >= ASH__GMRES_MAX)
            return ash__imp_why(s, ASH_ERR_SOLVER, "GMRES did not converge in %d iterations (residual %.3g of %.3g)", total, rn, bn);
        for (e = 0; e < n3; e++) im->kv[e] /= rn;
        memset(im->kg, 0, sizeof(double) * (ASH__GMRES_RESTART + 1));
        im->kg[0] = rn;
        for (j = 0; j < ASH__GMRES_RESTART && total < ASH__GMRES_MAX; j++, total++) {
            r = ash__imp_arnoldi(s, im, j);
            if (r != ASH_OK) return r;
            ash__imp_givens(im, j);
            im->gmres_iterations++;
            if (fabs(im->kg[j + 1]) <= 0.1 * ASH__CG_TOL * bn) { j++; total++; break; }
        }
        ash__imp_gmres_update(im, j, im->dv);
    }
}

/* dv for the assembled system: one solve with P where P is J (a uniform sheet, or the test
   hook that takes one-sided ends as given), otherwise GMRES on J preconditioned by P. */
static ash_result ash__imp_solve(ash_sheet *s, ash__implicit *im)
{
    ash_result r = ash__imp_prepare(s, im);
    if (r != ASH_OK) return r;
    if (!im->nonsym || im->border == ASH__BORDER_GIVEN) return ash__imp_apply(s, im, im->rhs, im->dv, ASH__CG_TOL);
    return ash__imp_gmres(s, im);
}

/* >>implicit step */

/* Writes v1 = v0 + dv and x1 = x0 + h v1 of every free mass into the other buffer. */
static void ash__imp_write(ash_sheet *s, const ash__implicit *im, double h)
{
    ash__grid *g = &s->g;
    int k;
    for (k = 0; k < im->n; k++)
        ash__point_update(s, &g->buf[s->cur], &g->buf[s->cur ^ 1], (size_t)im->node[k], im->dv + 3 * k, 1, 1, h);
}

/* One backward-Euler step of length h for every active point: reads g->buf[s->cur], writes
   g->buf[s->cur ^ 1] for the free masses (clamped ones are left to ash__advance_clamps, which
   the caller runs after). On failure nothing is written and s->err says why. */
static ash_result ash__implicit_advance(ash_sheet *s, double t, double h)
{
    ash__implicit *im = ash__implicit_get(s);
    ash_result r;
    if (!im) return ash__imp_why(s, ASH_ERR_NOMEM, "implicit: out of memory for the solver state");
    if (!ash__imp_key_matches(s, im)) {
        r = ash__imp_build_pattern(s, im);
        if (r != ASH_OK) return r;
    }
    r = ash__imp_clamp_targets(s, im, t, h);
    if (r != ASH_OK) return r;
    if (im->n == 0) return ASH_OK;
    s->stats.spring_evals += ash__imp_assemble(s, im, t, h);
    r = ash__imp_solve(s, im);
    if (r != ASH_OK) return r;
    ash__imp_contact_friction(s, im);
    ash__imp_write(s, im, h);
    return ASH_OK;
}


/* >>implicit driver */

/* From >>step, which calls into this section. */
static int ash__find_creases(ash_sheet *s, const int32_t *list, int n, int lmin);
static ash_result ash__refine_batch(ash_sheet *s, ash__batch *bt, int *full);
static double ash__now(const ash_sheet *s);
/* From >>self, through >>step's ash__self_interval. */
static ash_result ash__self_begin(ash_sheet *s);
static ash_result ash__self_pass(ash_sheet *s, double dt);
static ash_result ash__self_interval(ash_sheet *s, double dt);
static void ash__self_free(ash_sheet *s);

/* Total energy of the start state (for the track_energy test hook): refinement under either
   rule changes it by itself (new masses, re-lumped masses, split springs). */
static double ash__imp_energy(const ash_sheet *s)
{
    double k, g, e;
    ash_energy(s, &k, &g, &e);
    return k + g + e;
}

/* One implicit step of h from t over every active point. After it, as after an explicit
   sub-step, clamps move, the collision hook and the split condition run on every point;
   creases are refined and the step is re-run from the start state in buf[s->cur] (which the
   step does not touch, and where the new masses were interpolated), until no crease is found.
   The caller swaps the buffers. On failure s->err says why. */
static ash_result ash__implicit_substep(ash_sheet *s, double t, double h)
{
    int redo = 0;
    for (;;) {
        ash__batch bt;
        int full, n;
        double c0, t0 = ash__now(s);
        ash_result r;
        if (s->wind) ash__wind_pass(s, &s->g.buf[s->cur], t);
        r = ash__implicit_advance(s, t, h);
        if (r != ASH_OK) return r;
        n = s->level_start[ASH_MAX_LEVEL + 1];
        ash__advance_clamps(s, t, h);
        c0 = ash__now(s);
        ash__collide(s, s->g.active, n, t, h);
        s->stats.step.collision += ash__now(s) - c0;
        if (redo) s->stats.step.backup += c0 - t0;
        s->stats.substeps++;
        if (!s->desc.adaptive) return ASH_OK;
        bt.ncand = ash__find_creases(s, s->g.active, n, 0);
        if (bt.ncand == 0) return ASH_OK;
        c0 = ash__now(s);
        if (s->implicit->track_energy) s->implicit->refine_energy -= ash__imp_energy(s);
        r = ash__refine_batch(s, &bt, &full);
        s->stats.step.refinement += ash__now(s) - c0;
        if (r != ASH_OK) return ash__imp_why(s, r, "refinement failed (%s)", ash_result_string(r));
        if (!bt.refined) return ASH_OK; /* the budget deferred every candidate */
        if (s->implicit->track_energy) s->implicit->refine_energy += ash__imp_energy(s);
        s->stats.backups++;
        redo = 1;
    }
}

/* The implicit integrator's part of ash_step: `substeps` backward-Euler steps of T / substeps,
   each committed (buffers swapped, bodies' poses kept) before the next. */
static ash_result ash__implicit_step(ash_sheet *s)
{
    int n, N = s->desc.substeps;
    double h = s->desc.time_step / N;
    if (s->desc.self_collision && ash__self_begin(s) != ASH_OK)
        return ash__imp_why(s, ASH_ERR_NOMEM, "out of memory for self-collision");
    for (n = 0; n < N; n++) {
        ash_result r = ash__implicit_substep(s, s->time + n * h, h);
        if (r != ASH_OK) return r;
        s->cur ^= 1;
        ash__bodies_commit(s);
        if (ash__self_interval(s, h) != ASH_OK) return ash__imp_why(s, ASH_ERR_NOMEM, "out of memory for self-collision");
    }
    return ASH_OK;
}

/* >>step ------------------------------------------------------------------------------- */

/* Collects into g.work the due masses below max_level whose split condition holds in the
   buffer just written. */
static int ash__find_creases(ash_sheet *s, const int32_t *list, int n, int lmin)
{
    ash__grid *g = &s->g;
    const ash__buf *b = &g->buf[s->cur ^ 1];
    int k, nc = 0;
    for (k = 0; k < n; k++) {
        size_t i = (size_t)list[k];
        int lev = g->level[i];
        if (lev < lmin || lev >= s->desc.max_level) continue;
        if (ash__creased(s, b, i, lev)) { g->work[nc++] = (int32_t)i; g->mark[i] = 1; }
    }
    nc = ash__feature_candidates(s, nc); /* clears the marks */
    return nc;
}

static double ash__now(const ash_sheet *s) { return s->desc.clock(s->desc.clock_user); }

/* The end of a self-collision interval: the pass, and the start of the next interval. */
static ash_result ash__self_interval(ash_sheet *s, double dt)
{
    ash_result r;
    if (!s->desc.self_collision) return ASH_OK;
    r = ash__self_pass(s, dt);
    return r != ASH_OK ? r : ash__self_begin(s);
}

/* >>budget: desc.max_points and desc.step_budget. A batch that would not fit refines its
   candidates in order of priority while room lasts and defers the rest (they stay coarse for
   this sub-step and are tested again at their next one): candidates near a thin feature first
   (they keep an obstacle from passing through), then the largest crease angle above its
   tolerance, ties to the lower grid index. */

static int ash__over_time(const ash_sheet *s)
{
    return s->desc.step_budget > 0 && ash__now(s) - s->step_t0 > s->desc.step_budget;
}

/* The budget cannot take every candidate: each refinement adds at most 8 points. */
static int ash__budget_binds(const ash_sheet *s, int ncand)
{
    if (ash__over_time(s)) return 1;
    return s->desc.max_points > 0 && (double)s->g.t_count + 8.0 * ncand > (double)s->desc.max_points;
}

static double ash__refine_priority(const ash_sheet *s, size_t idx)
{
    const ash__buf *b = &s->g.buf[s->cur ^ 1];
    int lev = s->g.level[idx];
    if (!ash__creased(s, b, idx, lev)) return HUGE_VAL; /* a feature candidate */
    return ash__crease_angle(s, b, idx, lev) - ash__level_tolerance(s, s->desc.split_angle, lev);
}

static ash_result ash__refine_within_budget(ash_sheet *s, ash__batch *bt)
{
    int n = bt->ncand;
    while (n > 0 && !ash__over_time(s) && (s->desc.max_points == 0 || s->g.t_count + 8 <= s->desc.max_points)) {
        int k, best = 0;
        double pb = ash__refine_priority(s, (size_t)s->g.work[0]);
        size_t idx;
        ash_result r;
        for (k = 1; k < n; k++) {
            double pk = ash__refine_priority(s, (size_t)s->g.work[k]);
            if (pk > pb || (pk == pb && s->g.work[k] < s->g.work[best])) { pb = pk; best = k; }
        }
        idx = (size_t)s->g.work[best];
        s->g.work[best] = s->g.work[--n];
        r = ash__refine_node(s, bt, &idx);
        if (r != ASH_OK) return r;
    }
    s->stats.deferred += n;
    if (n > 0) s->stats.budget_bound = 1;
    return ASH_OK;
}

/* Refines the candidates in g.work (Section 4.2, steps 1-3): the set to re-run is left in
   g.work2. Returns 1 in *full when the whole sub-step must be re-run. */
static ash_result ash__refine_batch(ash_sheet *s, ash__batch *bt, int *full)
{
    int k, old_finest = s->finest;
    int64_t refined = s->stats.refinements;
    ash_result r = ASH_OK;
    if (s->desc.rule == ASH_RULE_CONSISTENT) ash__save_masses(s);
    bt->nrerun = 0;
    if (ash__budget_binds(s, bt->ncand)) {
        r = ash__refine_within_budget(s, bt);
    } else {
        for (k = 0; k < bt->ncand && r == ASH_OK; k++) {
            size_t idx = (size_t)s->g.work[k];
            r = ash__refine_node(s, bt, &idx);
        }
    }
    for (k = 0; k < bt->nrerun; k++) s->g.mark[s->g.work2[k]] = 0;
    bt->refined = (int)(s->stats.refinements - refined);
    if (r == ASH_OK && bt->refined == 0) { /* the budget deferred them all: nothing changed */
        ash__rebuild_lists(s);
        *full = 0;
        return ASH_OK;
    }
    ash__rebuild_lists(s);
    if (r != ASH_OK) return r;
    ash__compute_masses(s);
    if (s->desc.rule == ASH_RULE_CONSISTENT) ash__conserve_momentum(s);
    r = ash__bend_update(s);
    if (r != ASH_OK) return r;
    /* new masses at a finer level shrink the sub-step; re-lumped masses change every
       neighbour's acceleration: both need the whole sub-step again */
    *full = s->finest != old_finest || s->desc.rule == ASH_RULE_CONSISTENT;
    for (k = 0; k < s->nbodies; k++) *full |= s->bodies[k].dynamic; /* bodies re-integrate from the start */
    return ASH_OK;
}

/* One sub-step at tick tau, with refinement and re-runs until no split condition holds. */
static ash_result ash__substep(ash_sheet *s, int64_t tau, double t0)
{
    ash__grid *g;
    int L = s->desc.max_level, lmin = ash__lmin(s, tau);
    const int32_t *list;
    int n;
    for (;;) {
        int64_t h = (int64_t)1 << (L - s->finest);
        double tick = ash__dt_level(s, L), dtf = tick * (double)h, t = t0 + tick * (double)tau;
        ash__batch bt;
        int full = 0;
        double c0;
        g = &s->g;
        list = g->active;
        n = s->level_start[ASH_MAX_LEVEL + 1];
        if (s->wind && lmin == 0) ash__wind_pass(s, &g->buf[s->cur], t);
        ash__advance(s, list, n, lmin, tau, h, t, dtf);
        ash__advance_clamps(s, t, dtf);
        c0 = ash__now(s);
        ash__collide(s, list, n, t, dtf);
        s->stats.step.collision += ash__now(s) - c0;
        s->stats.substeps++;
        if (!s->desc.adaptive) return ASH_OK;
        bt.ncand = ash__find_creases(s, list, n, lmin);
        while (bt.ncand > 0) {
            double r0 = ash__now(s), r1;
            ash_result r = ash__refine_batch(s, &bt, &full);
            r1 = ash__now(s);
            s->stats.step.refinement += r1 - r0;
            if (r != ASH_OK) return r;
            if (!bt.refined) return ASH_OK; /* the sub-step stands as it was collided */
            if (full) break;
            /* Section 4.2 step 4: re-run the sub-step for the crease points, their neighbours
               and the new masses, from the state at the start of the sub-step */
            g = &s->g;
            ash__advance(s, g->work2, bt.nrerun, lmin, tau, h, t, dtf);
            ash__advance_clamps(s, t, dtf);
            c0 = ash__now(s);
            ash__collide(s, g->work2, bt.nrerun, t, dtf);
            s->stats.step.collision += ash__now(s) - c0;
            s->stats.backups++;
            bt.ncand = ash__find_creases(s, g->work2, bt.nrerun, lmin);
            s->stats.step.backup += ash__now(s) - r1;
        }
        if (!full) return ASH_OK;
        s->stats.backups++;
    }
}

/* 0 if a position or velocity is non-finite or a mass runs away faster than 10^4 sheet sizes per
   step: an unstable explicit step grows energy exponentially through finite values long
   before the first infinity, and a step that returned such a state would be silent garbage. No
   physical scene comes near the bound (a 1 m sheet at 1/60 s steps: 600 km/s). */
static int ash__all_finite(const ash_sheet *s)
{
    const ash__grid *g = &s->g;
    const ash__buf *b = &g->buf[s->cur];
    const double size = s->desc.size_x > s->desc.size_y ? s->desc.size_x : s->desc.size_y;
    const double vmax = 1e4 * size / s->desc.time_step, vmax2 = vmax * vmax;
    int k, n = s->level_start[ASH_MAX_LEVEL + 1];
    for (k = 0; k < n; k++) {
        size_t i = (size_t)g->active[k];
        double vx = (double)b->vx[i], vy = (double)b->vy[i], vz = (double)b->vz[i];
        double sum = (double)b->x[i] + (double)b->y[i] + (double)b->z[i] + vx + vy + vz;
        if (!ash__finite(sum) || !(vx * vx + vy * vy + vz * vz <= vmax2)) return 0;
    }
    return 1;
}

static void ash__begin_stats(ash_sheet *s)
{
    int q, k;
    for (q = 0; q < s->nbodies; q++) {
        s->bodies[q].contacts = 0;
        s->bodies[q].impulse[0] = s->bodies[q].impulse[1] = s->bodies[q].impulse[2] = 0;
    }
    for (k = 0; k < s->level_start[ASH_MAX_LEVEL + 1]; k++) {
        s->g.touched[s->g.active[k]] = 0;
        s->g.flags[s->g.active[k]] &= (uint8_t)~ASH__FLAG_LAYERED;
    }
    memset(&s->stats.step, 0, sizeof s->stats.step);
    s->stats.spring_evals = s->stats.substeps = s->stats.refinements = 0;
    s->stats.backups = s->stats.regenerations = 0;
    s->stats.collision_tests = s->stats.contacts = 0;
    s->stats.coarsenings = s->stats.thrash_cycles = 0;
    s->stats.coarsen_energy = s->stats.coarsen_move = 0;
    s->stats.deferred = 0;
    s->stats.budget_bound = 0;
    s->stats.self_contacts = s->stats.self_impacts = s->stats.self_zones = s->stats.self_freezes = 0;
}

static void ash__end_stats(ash_sheet *s, double t0)
{
    ash_stats *st = &s->stats;
    st->step.total = ash__now(s) - t0;
    st->step.dynamics = st->step.total - st->step.collision - st->step.backup - st->step.refinement -
                        st->step.coarsening;
    if (st->step.dynamics < 0) st->step.dynamics = 0;
    st->sum.coarsening += st->step.coarsening;
    st->coarsenings_sum += st->coarsenings;
    st->deferred_sum += st->deferred;
    st->thrash_cycles_sum += st->thrash_cycles;
    st->coarsen_energy_sum += st->coarsen_energy;
    if (st->coarsen_move > st->coarsen_move_max) st->coarsen_move_max = st->coarsen_move;
    st->sum.collision += st->step.collision;
    st->sum.self_collision += st->step.self_collision;
    st->sum.dynamics += st->step.dynamics;
    st->sum.backup += st->step.backup;
    st->sum.refinement += st->step.refinement;
    st->sum.total += st->step.total;
    st->spring_evals_sum += st->spring_evals;
    st->substeps_sum += st->substeps;
    st->refinements_sum += st->refinements;
    st->backups_sum += st->backups;
    st->active_points = s->level_start[ASH_MAX_LEVEL + 1];
    st->finest_level = s->finest;
    st->room = s->g.room;
    st->grid_nodes = (int)s->g.core_nodes;
}

/* A step that succeeds publishes its contact tallies (ash_get_body_contacts). */
static void ash__commit_contacts(ash_sheet *s)
{
    int q;
    for (q = 0; q < s->nbodies; q++) {
        ash__body *b = &s->bodies[q];
        b->last_contacts = b->contacts;
        memcpy(b->last_impulse, b->impulse, sizeof b->impulse);
    }
}

/* A user callback returned NaN or infinity during the step: it is undone and the callback named. */
static ash_result ash__refuse_garbage(ash_sheet *s)
{
    ash__rollback(s);
    return ash__fail(s, ASH_ERR_NOT_FINITE, "ash_step: %s; the step was rolled back", s->garbage);
}

ASHDEF ash_result ash_step(ash_sheet *s)
{
    double t0;
    int64_t tau, end, last;
    ash_result r;
    if (!s) return ASH_ERR_NULL;
    ash__clear_error(s);
    t0 = s->step_t0 = ash__now(s);
    r = ash__snapshot(s);
    if (r != ASH_OK) return ash__fail(s, r, "ash_step: no memory for the rollback snapshot");
    s->garbage[0] = 0;
    ash__begin_stats(s);
    if (!ash__integ(s)->multirate) {
        r = ash__implicit_step(s);
        if (r != ASH_OK && s->garbage[0]) return ash__refuse_garbage(s);
        if (r != ASH_OK) {
            char why[sizeof s->err];
            memcpy(why, s->err, sizeof why);
            ash__rollback(s);
            return ash__fail(s, r, "ash_step: %s; the step was rolled back", why);
        }
    }
    end = ash__integ(s)->multirate ? (int64_t)s->desc.substeps << s->desc.max_level : 0;
    if (s->desc.self_collision && ash__self_begin(s) != ASH_OK) {
        ash__rollback(s);
        return ash__fail(s, ASH_ERR_NOMEM, "ash_step: out of memory for self-collision; the step was rolled back");
    }
    for (tau = 0, last = 0; tau < end;) {
        r = ash__substep(s, tau, s->time);
        if (r != ASH_OK && s->garbage[0]) return ash__refuse_garbage(s);
        if (r != ASH_OK) {
            ash__rollback(s);
            return ash__fail(s, r, "ash_step: refinement failed (%s); the step was rolled back",
                             ash_result_string(r));
        }
        s->cur ^= 1;
        ash__bodies_commit(s);
        tau += (int64_t)1 << (s->desc.max_level - s->finest);
        if (s->desc.self_collision && (tau & (((int64_t)1 << s->desc.max_level) - 1)) == 0) {
            int64_t j = tau >> s->desc.max_level, every = s->desc.self_passes > 0 ?
                (s->desc.substeps + s->desc.self_passes - 1) / s->desc.self_passes : 1;
            if (j % every == 0 || j == s->desc.substeps) {
                if (ash__self_interval(s, (double)(j - last) * s->desc.time_step / s->desc.substeps) != ASH_OK) {
                    ash__rollback(s);
                    return ash__fail(s, ASH_ERR_NOMEM, "ash_step: out of memory for self-collision; the step was rolled back");
                }
                last = j;
            }
        }
    }
    if (s->garbage[0]) return ash__refuse_garbage(s);
    if (!ash__all_finite(s)) {
        ash__rollback(s);
        return ash__fail(s, ASH_ERR_DIVERGED,
                         "ash_step: a position or velocity became non-finite or ran away (faster "
                         "than 1e4 sheet sizes per step) at t = %g s; the step was rolled back "
                         "(reduce time_step or raise substeps)",
                         s->time);
    }
    s->time = s->snap_time + s->desc.time_step;
    if (s->desc.coarsen && (r = ash__coarsen(s)) != ASH_OK) {
        ash__rollback(s);
        return ash__fail(s, r, "ash_step: out of memory for the bending pairs of the coarsened sheet; the step was rolled back");
    }
    ash__clear_undo(s);
    s->stats.steps++;
    ash__end_stats(s, t0);
    ash__commit_contacts(s);
    return ASH_OK;
}

/* >>validate --------------------------------------------------------------------------- */

/* The value fields of ash_desc, one row each (see ash_desc_field in the declarations): member, type, flags, the
   range ash_desc_check enforces, the range scene files accept, unit, default (three numbers;
   the scalars use the first), enum names, scene-file [section] and key, and a line of doc.
   A new field is its struct member and one row here. */
#define ASH__FIELD(member, type, flags, lo, hi, file_lo, file_hi, unit, d0, d1, d2, names, section, key, doc) \
    {#member, ASH_FIELD_##type, offsetof(ash_desc, member), flags, lo, hi, file_lo, file_hi, unit, {d0, d1, d2}, \
     names, section, key, doc}
#define ASH__INF HUGE_VAL
/* The default cloth's bending rigidity, N m: 0.1 gf cm^2/cm, inside the 0.01-0.3 gf cm^2/cm that
   Kawabata's KES-FB2 bending tester gives for apparel fabrics; with the default 100 g/m^2 its
   bending length (B / w)^(1/3) is 2.2 cm, a light cotton's on Peirce's cantilever (1-5 cm). */
#define ASH__CLOTH_BENDING 9.807e-6

static const char *const ash__rule_names[] = {"paper", "consistent", NULL};
static const char *const ash__integrator_names[] = {"explicit", "symplectic", "implicit", NULL};
typedef char ash__rule_names_cover_the_enum[sizeof ash__rule_names / sizeof ash__rule_names[0] == ASH_RULE_COUNT + 1 ? 1 : -1];
typedef char ash__integrator_names_cover_the_enum[sizeof ash__integrator_names / sizeof ash__integrator_names[0] ==
                                                  ASH_INTEGRATOR_COUNT + 1 ? 1 : -1];
/* ash_desc_set writes an enum field as an int */
typedef char ash__enums_are_int_sized[sizeof(ash_rule) == sizeof(int) && sizeof(ash_integrator) == sizeof(int) ? 1 : -1];

static const ash_desc_field ash__desc_fields[] = {
    ASH__FIELD(nx, INT, ASH_FIELD_SIZE, 2, 65536, 2, 4096, "", 10, 0, 0, NULL, "sheet", "nx",
               "level-0 masses across u"),
    ASH__FIELD(ny, INT, ASH_FIELD_SIZE, 2, 65536, 2, 4096, "", 10, 0, 0, NULL, "sheet", "ny",
               "level-0 masses across v (scene files: nx when not given)"),
    ASH__FIELD(size_x, REAL, ASH_FIELD_LO_OPEN, 0, ASH__INF, 0, 1e6, "m", 1, 0, 0, NULL, "sheet", NULL,
               "side length along u (scene files: size)"),
    ASH__FIELD(size_y, REAL, ASH_FIELD_LO_OPEN, 0, ASH__INF, 0, 1e6, "m", 1, 0, 0, NULL, "sheet", NULL,
               "side length along v (scene files: size)"),
    ASH__FIELD(origin, VEC3, 0, -ASH__INF, ASH__INF, -1e6, 1e6, "m", 0, 0, 0, NULL, "sheet", "origin",
               "position of material point (0, 0)"),
    ASH__FIELD(axis_u, VEC3, ASH_FIELD_UNIT, -ASH__INF, ASH__INF, -1e6, 1e6, "", 1, 0, 0, NULL, "sheet", "axis_u",
               "unit direction of u in space (scene files normalise it)"),
    ASH__FIELD(axis_v, VEC3, ASH_FIELD_UNIT, -ASH__INF, ASH__INF, -1e6, 1e6, "", 0, 1, 0, NULL, "sheet", "axis_v",
               "unit direction of v in space, not parallel to axis_u (scene files normalise it)"),
    ASH__FIELD(mass, REAL, ASH_FIELD_LO_OPEN, 0, ASH__INF, 0, 1e9, "kg", 0.1, 0, 0, NULL, "sheet", "mass",
               "total mass of the level-0 sheet"),
    ASH__FIELD(stiffness, REAL, ASH_FIELD_LO_OPEN, 0, ASH__INF, 0, 1e12, "N/m", 100, 0, 0, NULL, "sheet", "stiffness",
               "level-0 spring constant k"),
    ASH__FIELD(damping, REAL, 0, 0, ASH__INF, 0, 1e12, "N s/m", 0.2, 0, 0, NULL, "sheet", "damping",
               "level-0 dashpot c along each spring"),
    ASH__FIELD(gravity, VEC3, 0, -ASH__INF, ASH__INF, -1e6, 1e6, "m/s^2", 0, 0, -9.81, NULL, "sheet", "gravity",
               "gravitational acceleration"),
    ASH__FIELD(bending, REAL, 0, 0, ASH__INF, 0, 1e6, "N m", ASH__CLOTH_BENDING, 0, 0, NULL, "sheet", "bending",
               "bending rigidity per unit width B (THE MODEL, Bending); 0: none, the paper's membrane"),
    ASH__FIELD(drag, REAL, 0, 0, ASH__INF, 0, 1e6, "1/s", 0, 0, 0, NULL, "sheet", "drag",
               "air drag per unit mass: force -drag m v"),
    ASH__FIELD(air_density, REAL, 0, 0, ASH__INF, 0, 1e4, "kg/m^3", 1.2, 0, 0, NULL, "sheet", "air_density",
               "density of the air the wind's drag and lift act through"),
    ASH__FIELD(wind, VEC3, 0, -ASH__INF, ASH__INF, -1e3, 1e3, "m/s", 0, 0, 0, NULL, "sheet", "wind",
               "wind velocity (desc.wind_fn replaces it)"),
    ASH__FIELD(wind_drag, REAL, 0, 0, ASH__INF, 0, 100, "", 0, 0, 0, NULL, "sheet", "wind_drag",
               "C_d: pressure drag coefficient of the surface's triangles (THE MODEL, Wind)"),
    ASH__FIELD(wind_lift, REAL, 0, 0, ASH__INF, 0, 100, "", 0, 0, 0, NULL, "sheet", "wind_lift",
               "C_l: lift coefficient of the surface's triangles"),
    ASH__FIELD(time_step, REAL, ASH_FIELD_LO_OPEN, 0, ASH__INF, 0, 1e3, "s", 1.0 / 60.0, 0, 0, NULL, "solver", "time_step",
               "one step T"),
    ASH__FIELD(substeps, INT, 0, 0, 1000000, 0, 1000000, "", 0, 0, 0, NULL, "solver", "substeps",
               "level-0 sub-steps per step; 0: the smallest stable count (implicit: 1)"),
    ASH__FIELD(split_angle, REAL, 0, 0, ASH__INF, 0, 180, "deg", 25, 0, 0, NULL, "adaptivity", "split_angle",
               "S: a level-l mass refines where opposite springs bend by more than S + l dS"),
    ASH__FIELD(split_angle_step, REAL, 0, 0, ASH__INF, 0, 180, "deg", 15, 0, 0, NULL, "adaptivity", "split_angle_step",
               "dS: split tolerance added per level"),
    ASH__FIELD(max_level, INT, 0, 0, ASH_MAX_LEVEL, 0, ASH_MAX_LEVEL, "", 3, 0, 0, NULL, "adaptivity", "max_level",
               "deepest level"),
    ASH__FIELD(initial_room, INT, 0, 0, ASH_MAX_LEVEL, 0, ASH_MAX_LEVEL, "", 2, 0, 0, NULL, "adaptivity", "initial_room",
               "levels of room in the first grid (it grows on demand)"),
    ASH__FIELD(start_level, INT, 0, 0, ASH_MAX_LEVEL, 0, ASH_MAX_LEVEL, "", 0, 0, 0, NULL, "adaptivity", "start_level",
               "refine the whole sheet to this level at create, <= max_level"),
    ASH__FIELD(adaptive, BOOL, 0, -ASH__INF, ASH__INF, 0, 1, "", 1, 0, 0, NULL, "adaptivity", "adaptive",
               "the split condition refines (off: only explicit refinement)"),
    ASH__FIELD(coarsen, BOOL, 0, 0, 1, 0, 1, "", 1, 0, 0, NULL, "adaptivity", "coarsen",
               "remove refined patches that stay flat (THE MODEL, Coarsening); off is the paper's behaviour"),
    ASH__FIELD(unsplit_angle, REAL, ASH_FIELD_IF_COARSEN, 0, ASH__INF, 0, 180, "deg", 10, 0, 0, NULL, "adaptivity", "unsplit_angle",
               "U: a level-l patch is flat while its angles are below U + l dS; < split_angle"),
    ASH__FIELD(coarsen_steps, INT, ASH_FIELD_IF_COARSEN, 1, 65535, 1, 65535, "", 30, 0, 0, NULL, "adaptivity", "coarsen_steps",
               "consecutive flat steps before a patch is removed"),
    ASH__FIELD(coarsen_lookahead, INT, ASH_FIELD_IF_COARSEN, 0, 65535, 0, 65535, "", 10, 0, 0, NULL, "adaptivity",
               "coarsen_lookahead", "a patch goes only if it would still pass the split test this many steps ahead; 0: off"),
    ASH__FIELD(coarsen_in_contact, BOOL, ASH_FIELD_IF_COARSEN, 0, 1, 0, 1, "", 1, 0, 0, NULL, "adaptivity", "coarsen_in_contact",
               "a patch near a body may go when the coarse surface stays outside every body and no edge of one lies under it"),
    ASH__FIELD(rule, ENUM, 0, 0, ASH_RULE_COUNT - 1, 0, ASH_RULE_COUNT - 1, "", ASH_RULE_CONSISTENT, 0, 0, ash__rule_names, "adaptivity", "rule",
               "paper: equal masses, stiffness doubled per level; consistent: mass and stiffness per area kept"),
    ASH__FIELD(integrator, ENUM, 0, 0, ASH_INTEGRATOR_COUNT - 1, 0, ASH_INTEGRATOR_COUNT - 1, "", ASH_SYMPLECTIC_EULER, 0, 0,
               ash__integrator_names, "solver", "integrator", "explicit (forward), symplectic or implicit (backward) Euler"),
    ASH__FIELD(check_stability, BOOL, 0, -ASH__INF, ASH__INF, 0, 1, "", 1, 0, 0, NULL, "solver", "check_stability",
               "refuse a sub-step above the explicit stability bound"),
    ASH__FIELD(thickness, REAL, 0, 0, ASH__INF, 0, 1e3, "m", 0.005, 0, 0, NULL, "sheet", "thickness",
               "collision radius of a point"),
    ASH__FIELD(self_collision, BOOL, 0, 0, 1, 0, 1, "", 0, 0, 0, NULL, "sheet", "self_collision",
               "the sheet's layers keep desc.thickness apart and never pass through each other (needs thickness > 0)"),
    ASH__FIELD(self_friction, REAL, 0, 0, ASH__INF, 0, 100, "", 0.3, 0, 0, NULL, "sheet", "self_friction",
               "Coulomb friction coefficient between layers of the sheet"),
    ASH__FIELD(self_passes, INT, 0, 0, 1000000, 0, 1000000, "", 2, 0, 0, NULL, "solver", "self_passes",
               "self-collision passes per step at level-0 sub-step ends (implicit: every step); 0: after every level-0 sub-step"),
    ASH__FIELD(max_points, INT, 0, 0, 1e9, 0, 1e9, "", 0, 0, 0, NULL, "adaptivity", "max_points",
               "budget: refinement waits past this many active points; 0: no cap, else >= the start level's points"),
    ASH__FIELD(step_budget, REAL, 0, 0, ASH__INF, 0, 1e6, "s", 0, 0, 0, NULL, "adaptivity", "step_budget",
               "budget: refinement waits once a step has run this long (desc.clock); 0: none")
};
enum { ASH__DESC_FIELDS = (int)(sizeof ash__desc_fields / sizeof ash__desc_fields[0]) };

ASHDEF int ash_desc_field_count(void) { return ASH__DESC_FIELDS; }

ASHDEF const ash_desc_field *ash_desc_field_at(int i)
{
    return i >= 0 && i < ASH__DESC_FIELDS ? &ash__desc_fields[i] : NULL;
}

ASHDEF const ash_desc_field *ash_desc_field_named(const char *name)
{
    int i;
    for (i = 0; name && i < ASH__DESC_FIELDS; i++)
        if (strcmp(ash__desc_fields[i].name, name) == 0) return &ash__desc_fields[i];
    return NULL;
}

static int ash__field_width(const ash_desc_field *f) { return f->type == ASH_FIELD_VEC3 ? 3 : 1; }
static int ash__field_is_int(const ash_desc_field *f) { return f->type <= ASH_FIELD_ENUM; }

ASHDEF void ash_desc_get(const ash_desc *desc, const ash_desc_field *f, double v[3])
{
    const unsigned char *p = (const unsigned char *)desc + f->offset;
    v[0] = v[1] = v[2] = 0;
    if (ash__field_is_int(f)) {
        int x;
        memcpy(&x, p, sizeof x);
        v[0] = x;
    } else {
        memcpy(v, p, sizeof(double) * (size_t)ash__field_width(f));
    }
}

ASHDEF void ash_desc_set(ash_desc *desc, const ash_desc_field *f, const double v[3])
{
    unsigned char *p = (unsigned char *)desc + f->offset;
    if (ash__field_is_int(f)) {
        int x = (int)v[0];
        memcpy(p, &x, sizeof x);
    } else {
        memcpy(p, v, sizeof(double) * (size_t)ash__field_width(f));
    }
}

ASHDEF ash_desc ash_desc_default(void)
{
    ash_desc d;
    int i;
    memset(&d, 0, sizeof d);
    for (i = 0; i < ASH__DESC_FIELDS; i++) ash_desc_set(&d, &ash__desc_fields[i], ash__desc_fields[i].def);
    return d;
}

ASHDEF ash_desc ash_desc_paper(void)
{
    ash_desc d = ash_desc_default();
    d.rule = ASH_RULE_PAPER;
    d.integrator = ASH_EXPLICIT_EULER;
    d.bending = 0;
    d.coarsen = 0;
    d.coarsen_in_contact = 0;
    return d;
}

/* Writes a failure message into msg (cap bytes, may be NULL) and returns r. */
static ash_result ash__say(char *msg, size_t cap, ash_result r, const char *fmt, ...)
{
    if (msg && cap) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(msg, cap, fmt, ap);
        va_end(ap);
    }
    return r;
}

/* "desc.name" or "desc.name[k]" for component k of a VEC3. */
static void ash__field_label(const ash_desc_field *f, int k, char *out, size_t cap)
{
    if (f->type == ASH_FIELD_VEC3) snprintf(out, cap, "desc.%s[%d]", f->name, k);
    else snprintf(out, cap, "desc.%s", f->name);
}

/* The rule of field f as text: "> 0 N/m", "in 0..10", "0 or 1", "paper (0) or consistent (1)". */
static void ash__field_rule(const ash_desc_field *f, char *out, size_t cap)
{
    const char *sp = f->unit[0] ? " " : "", *ge = (f->flags & ASH_FIELD_LO_OPEN) ? ">" : ">=";
    if (f->type == ASH_FIELD_ENUM) {
        size_t n = 0;
        int k;
        out[0] = '\0';
        for (k = 0; f->names[k] && n < cap; k++)
            n += (size_t)snprintf(out + n, cap - n, "%s%s (%d)", k ? (f->names[k + 1] ? ", " : " or ") : "", f->names[k], k);
    } else if (ash__field_is_int(f) && f->hi == f->lo + 1) {
        snprintf(out, cap, "%.0f or %.0f", f->lo, f->hi);
    } else if (ash__field_is_int(f)) {
        snprintf(out, cap, "in %.0f..%.0f", f->lo, f->hi);
    } else if (f->hi == ASH__INF) {
        snprintf(out, cap, "%s %g%s%s", ge, f->lo, sp, f->unit);
    } else {
        snprintf(out, cap, "%s %g and <= %g%s%s", ge, f->lo, f->hi, sp, f->unit);
    }
}

/* Field f of d against its row: finite (pass 0) or in range and, for a unit vector, of
   length 1 (pass 1). */
static ash_result ash__check_field(const ash_desc *d, const ash_desc_field *f, int pass, char *msg, size_t cap)
{
    char label[64], rule[160];
    double v[3];
    int k;
    ash_desc_get(d, f, v);
    for (k = 0; k < ash__field_width(f); k++) {
        int low = (f->flags & ASH_FIELD_LO_OPEN) ? !(v[k] > f->lo) : !(v[k] >= f->lo), high = v[k] > f->hi;
        ash__field_label(f, k, label, sizeof label);
        if (pass == 0 && !ash__finite(v[k])) return ash__say(msg, cap, ASH_ERR_NOT_FINITE, "%s must be finite (got %g)", label, v[k]);
        if (pass == 0 || (!low && !high)) continue;
        ash__field_rule(f, rule, sizeof rule);
        return ash__say(msg, cap, high && (f->flags & ASH_FIELD_SIZE) ? ASH_ERR_SIZE : ASH_ERR_RANGE, "%s must be %s (got %g)",
                        label, rule, v[k]);
    }
    if (pass == 1 && (f->flags & ASH_FIELD_UNIT) && !(fabs(ash__norm(v) - 1.0) < 1e-6))
        return ash__say(msg, cap, ASH_ERR_RANGE, "desc.%s must be a unit vector (its length is %g)", f->name, ash__norm(v));
    return ASH_OK;
}

/* The stability bound (explicit integrators): a count of sub-steps that keeps below it must
   exist, and a given count must be below it while check_stability is on. */
static ash_result ash__check_stability(const ash_desc *d, char *msg, size_t cap)
{
    const char *name = ash__integrator_names[d->integrator];
    double bound;
    if (!ash__integrators[d->integrator].stable) return ASH_OK;
    bound = ash_stable_substep(d);
    if (d->substeps == 0 || d->check_stability) {
        if (!(bound > 0) && d->bending > 0 && !(d->drag > 0))
            return ash__say(msg, cap, ASH_ERR_UNSTABLE, "desc.drag: %s Euler with bending has no stable sub-step without drag (the "
                            "bending modes out of the plane have no dashpot; got %g 1/s; set desc.drag > 0, desc.bending = 0 or "
                            "use the symplectic integrator)", name, d->drag);
        if (!(bound > 0))
            return ash__say(msg, cap, ASH_ERR_UNSTABLE, "desc.damping: %s Euler has no stable sub-step without damping (got %g N s/m; "
                            "raise desc.damping or use the symplectic integrator)", name, d->damping);
    }
    if (d->substeps == 0 && ceil(d->time_step / (0.9 * bound)) > 1000000)
        return ash__say(msg, cap, ASH_ERR_UNSTABLE, "desc.time_step: %g s needs %.3g sub-steps per step to stay below the "
                        "stability bound %g s of %s Euler (at most 1000000)", d->time_step, ceil(d->time_step / (0.9 * bound)), bound, name);
    if (d->substeps > 0 && d->check_stability && !(d->time_step / d->substeps < bound))
        return ash__say(msg, cap, ASH_ERR_UNSTABLE, "desc.substeps: a sub-step of %g s (%d per step) exceeds the stability bound %g s of %s "
                        "Euler (raise desc.substeps to %d, 0 for automatic, or set desc.check_stability = 0)",
                        d->time_step / d->substeps, d->substeps, bound, name, (int)ceil(d->time_step / (0.9 * bound)));
    return ASH_OK;
}

/* The rules that join fields, after each field has passed its own. */
static ash_result ash__check_across(const ash_desc *d, char *msg, size_t cap)
{
    ash__grid g;
    if (d->start_level > d->max_level)
        return ash__say(msg, cap, ASH_ERR_RANGE, "desc.start_level must be <= desc.max_level = %d (got %d)", d->max_level, d->start_level);
    if (d->coarsen && !(d->unsplit_angle < d->split_angle))
        return ash__say(msg, cap, ASH_ERR_RANGE, "desc.unsplit_angle must be < desc.split_angle = %g deg with desc.coarsen on (got %g)",
                        d->split_angle, d->unsplit_angle);
    if (d->self_collision && !(d->thickness > 0))
        return ash__say(msg, cap, ASH_ERR_RANGE, "desc.thickness must be > 0 m with desc.self_collision on: it is the "
                        "layers' distance (got %g)", d->thickness);
    if (!d->allocator.alloc != !d->allocator.free)
        return ash__say(msg, cap, ASH_ERR_NULL, "desc.allocator: alloc and free must both be set or both be NULL");
    if (d->max_points > 0) {
        double start = ((double)(d->nx - 1) * ldexp(1.0, d->start_level) + 1) * ((double)(d->ny - 1) * ldexp(1.0, d->start_level) + 1);
        if (d->max_points < start)
            return ash__say(msg, cap, ASH_ERR_RANGE, "desc.max_points must be 0 or at least the %.0f points of the sheet at "
                            "desc.start_level = %d (got %d)", start, d->start_level, d->max_points);
    }
    if (ash__grid_geometry(d->nx, d->ny, d->max_level, &g) != ASH_OK)
        return ash__say(msg, cap, ASH_ERR_SIZE, "desc.max_level: a %d x %d sheet refined to level %d needs more than 2^31 grid nodes "
                        "(lower desc.max_level, desc.nx or desc.ny)", d->nx, d->ny, d->max_level);
    return ash__check_stability(d, msg, cap);
}

ASHDEF ash_result ash_desc_check(const ash_desc *d, char *msg, size_t cap)
{
    int pass, i;
    if (msg && cap) msg[0] = '\0';
    if (!d) return ash__say(msg, cap, ASH_ERR_NULL, "desc is NULL");
    for (pass = 0; pass < 2; pass++) /* every value finite first, then every range */
        for (i = 0; i < ASH__DESC_FIELDS; i++) {
            const ash_desc_field *f = &ash__desc_fields[i];
            ash_result r;
            if ((f->flags & ASH_FIELD_IF_COARSEN) && !d->coarsen) continue; /* unused */
            r = ash__check_field(d, f, pass, msg, cap);
            if (r != ASH_OK) return r;
        }
    return ash__check_across(d, msg, cap);
}

/* substeps = 0: the smallest count inside the stability bound, with a 10 % margin (1 for an
   integrator without a bound). desc has passed ash_desc_check. */
static void ash__resolve_substeps(ash_desc *d)
{
    double n;
    if (d->substeps > 0) return;
    if (!ash__integrators[d->integrator].stable) { d->substeps = 1; return; }
    n = ceil(d->time_step / (0.9 * ash_stable_substep(d)));
    d->substeps = n < 1 ? 1 : (int)n;
}

/* >>lifecycle -------------------------------------------------------------------------- */

static void ash__place_level0(ash_sheet *s)
{
    ash__grid *g = &s->g;
    const ash_desc *d = &s->desc;
    int i, j, sp = 1 << g->room, b;
    for (j = 0; j < d->ny; j++)
        for (i = 0; i < d->nx; i++) {
            size_t idx = ash__idx(g, i * sp, j * sp);
            double u = i * s->hx, v = j * s->hy;
            for (b = 0; b < 2; b++) {
                ash__buf *f = &g->buf[b];
                f->x[idx] = d->origin[0] + u * d->axis_u[0] + v * d->axis_v[0];
                f->y[idx] = d->origin[1] + u * d->axis_u[1] + v * d->axis_v[1];
                f->z[idx] = d->origin[2] + u * d->axis_u[2] + v * d->axis_v[2];
            }
            g->level[idx] = 0;
            ash__tree_insert(g, (int32_t)idx);
        }
}

ASHDEF ash_result ash_create(const ash_desc *desc, ash_sheet **out)
{
    ash_allocator al;
    ash_sheet *s;
    ash_desc d;
    ash_result r;
    int room;
    if (!out) return ASH_ERR_NULL;
    *out = NULL;
    if (!desc) return ASH_ERR_NULL;
    d = *desc;
    {
        char msg[256];
        r = ash_desc_check(&d, msg, sizeof msg);
        if (r != ASH_OK) {
            if (d.log) d.log(d.log_user, ASH_LOG_ERROR, msg);
            return r;
        }
    }
    ash__resolve_substeps(&d);
    if (!d.clock) d.clock = ash__default_clock;
    if (d.allocator.alloc) al = d.allocator;
    else { al.alloc = ash__default_alloc; al.free = ash__default_free; al.user = NULL; }
    s = (ash_sheet *)ash__alloc(&al, sizeof *s);
    if (!s) return ASH_ERR_NOMEM;
    memset(s, 0, sizeof *s);
    s->desc = d;
    s->al = al;
    s->hx = d.size_x / (d.nx - 1);
    s->hy = d.size_y / (d.ny - 1);
    s->particle_mass = d.mass / ((double)d.nx * d.ny);
    s->density = d.mass / (d.size_x * d.size_y);
    s->wind = ash__has_wind(&d);
    s->feature_scan = ASH__FEATURE_SCAN;
    room = d.initial_room < d.max_level ? d.initial_room : d.max_level;
    if (room < d.start_level) room = d.start_level;
    r = ash__grid_geometry(d.nx, d.ny, room, &s->g);
    if (r == ASH_OK) r = ash__grid_alloc(&al, &s->g, ash__integrators[d.integrator].pending);
    if (r != ASH_OK) {
        ash__free(&al, s, sizeof *s);
        return r;
    }
    ash__setup_levels(s);
    ash__setup_offsets(s);
    ash__place_level0(s);
    ash__rebuild_lists(s);
    ash__compute_masses(s);
    if (d.bending > 0) {
        s->bend = (ash__bending *)ash__alloc(&al, sizeof *s->bend);
        if (!s->bend) { ash_destroy(s); return ASH_ERR_NOMEM; }
        memset(s->bend, 0, sizeof *s->bend);
    }
    r = ash__bend_update(s);
    if (r != ASH_OK) { ash_destroy(s); return r; }
    if (d.start_level > 0) {
        r = ash_refine_region(s, 0.0, 0.0, 1.0, 1.0, d.start_level);
        if (r != ASH_OK) {
            ash_destroy(s);
            return r;
        }
    }
    s->stats.active_points = s->level_start[ASH_MAX_LEVEL + 1];
    s->stats.room = s->g.room;
    s->stats.grid_nodes = (int)s->g.core_nodes;
    s->stats.finest_level = s->finest;
    *out = s;
    return ASH_OK;
}

ASHDEF void ash_destroy(ash_sheet *s)
{
    ash_allocator al;
    if (!s) return;
    al = s->al;
    ash__implicit_free(s);
    ash__self_free(s);
    if (s->bend) { ash__bend_free(&al, s->bend); ash__free(&al, s->bend, sizeof *s->bend); }
    ash__grid_free(&al, &s->g);
    ash__free(&al, s->snap_ij, sizeof(int32_t) * 2 * s->snap_cap);
    ash__free(&al, s->snap_state, sizeof(ash_real) * 6 * s->snap_cap);
    ash__free(&al, s->clamps, sizeof(ash__clamp) * (size_t)s->clamp_cap);
    {
        int q;
        for (q = 0; q < s->nbodies; q++) ash__body_free(&al, &s->bodies[q]);
        ash__free(&al, s->bodies, sizeof(ash__body) * (size_t)s->bodies_cap);
    }
    ash__free(&al, s, sizeof *s);
}

/* >>clamps ----------------------------------------------------------------------------- */

static size_t ash__clamp_idx(const ash__grid *g, const ash__clamp *cl)
{
    int sh = ASH_MAX_LEVEL - g->room;
    return ash__idx(g, cl->fi >> sh, cl->fj >> sh);
}

/* The pin's coordinates as the state hash takes them: a level-0 mass's (i, j), as ash_clamp
   names it (so the hashes of clamped scenes do not depend on how a pin is stored), else the
   fine coordinates made negative, which no level-0 pair is. */
static void ash__pin_key(const ash__clamp *cl, int ij[2])
{
    ij[0] = cl->fi >> ASH_MAX_LEVEL;
    ij[1] = cl->fj >> ASH_MAX_LEVEL;
    if ((ij[0] << ASH_MAX_LEVEL) != cl->fi || (ij[1] << ASH_MAX_LEVEL) != cl->fj) {
        ij[0] = -1 - cl->fi;
        ij[1] = -1 - cl->fj;
    }
}

static int ash__find_clamp(const ash_sheet *s, int32_t fi, int32_t fj)
{
    int c;
    for (c = 0; c < s->nclamps; c++)
        if (s->clamps[c].fi == fi && s->clamps[c].fj == fj) return c;
    return -1;
}

/* The clamp holding grid index idx, or -1. */
static int ash__clamp_of(const ash_sheet *s, size_t idx)
{
    int i, j, sh = ASH_MAX_LEVEL - s->g.room;
    ash__ij(&s->g, idx, &i, &j);
    return ash__find_clamp(s, i << sh, j << sh);
}

/* Pins the active point at grid index idx (pinning again replaces the path). */
static ash_result ash__pin_idx(ash_sheet *s, size_t idx, ash_path_fn path, void *user, const char *call)
{
    ash__grid *g = &s->g;
    int i, j, c, sh = ASH_MAX_LEVEL - g->room;
    ash__clamp *cl;
    ash__ij(g, idx, &i, &j);
    c = ash__find_clamp(s, i << sh, j << sh);
    if (c < 0 && s->nclamps == s->clamp_cap) {
        int cap = s->clamp_cap ? 2 * s->clamp_cap : 8;
        ash__clamp *n = (ash__clamp *)ash__alloc(&s->al, sizeof(ash__clamp) * (size_t)cap);
        if (!n) return ash__fail(s, ASH_ERR_NOMEM, "%s: out of memory", call);
        if (s->nclamps) memcpy(n, s->clamps, sizeof(ash__clamp) * (size_t)s->nclamps);
        ash__free(&s->al, s->clamps, sizeof(ash__clamp) * (size_t)s->clamp_cap);
        s->clamps = n;
        s->clamp_cap = cap;
    }
    if (c < 0) c = s->nclamps++;
    cl = &s->clamps[c];
    cl->fi = i << sh;
    cl->fj = j << sh;
    cl->path = path;
    cl->user = user;
    cl->body = -1;
    cl->offset[0] = cl->offset[1] = cl->offset[2] = 0;
    cl->anchor[0] = g->buf[s->cur].x[idx];
    cl->anchor[1] = g->buf[s->cur].y[idx];
    cl->anchor[2] = g->buf[s->cur].z[idx];
    g->flags[idx] |= ASH__FLAG_CLAMPED;
    return ASH_OK;
}

static ash_result ash__unpin_idx(ash_sheet *s, size_t idx, const char *call)
{
    int i, j, c, sh = ASH_MAX_LEVEL - s->g.room;
    ash__ij(&s->g, idx, &i, &j);
    c = ash__find_clamp(s, i << sh, j << sh);
    if (c < 0) return ash__fail(s, ASH_ERR_RANGE, "%s: the point is not pinned", call);
    s->g.flags[idx] &= (uint8_t)~ASH__FLAG_CLAMPED;
    s->clamps[c] = s->clamps[--s->nclamps];
    return ASH_OK;
}

ASHDEF ash_result ash_clamp(ash_sheet *s, int i, int j, ash_path_fn path, void *user)
{
    if (!s) return ASH_ERR_NULL;
    ash__clear_error(s);
    if (i < 0 || j < 0 || i >= s->desc.nx || j >= s->desc.ny)
        return ash__fail(s, ASH_ERR_RANGE, "ash_clamp: (%d, %d) is outside the %d x %d grid", i, j, s->desc.nx, s->desc.ny);
    return ash__pin_idx(s, ash__idx(&s->g, i << s->g.room, j << s->g.room), path, user, "ash_clamp");
}

ASHDEF ash_result ash_unclamp(ash_sheet *s, int i, int j)
{
    if (!s) return ASH_ERR_NULL;
    ash__clear_error(s);
    if (i < 0 || j < 0 || i >= s->desc.nx || j >= s->desc.ny ||
        ash__find_clamp(s, i << ASH_MAX_LEVEL, j << ASH_MAX_LEVEL) < 0)
        return ash__fail(s, ASH_ERR_RANGE, "ash_unclamp: (%d, %d) is not clamped", i, j);
    return ash__unpin_idx(s, ash__idx(&s->g, i << s->g.room, j << s->g.room), "ash_unclamp");
}

ASHDEF ash_result ash_pin(ash_sheet *s, int k, ash_path_fn path, void *user)
{
    if (!s) return ASH_ERR_NULL;
    ash__clear_error(s);
    if (k < 0 || k >= s->level_start[ASH_MAX_LEVEL + 1])
        return ash__fail(s, ASH_ERR_RANGE, "ash_pin: point %d is not active (0..%d)", k, s->level_start[ASH_MAX_LEVEL + 1] - 1);
    return ash__pin_idx(s, (size_t)s->g.active[k], path, user, "ash_pin");
}

ASHDEF ash_result ash_unpin(ash_sheet *s, int k)
{
    if (!s) return ASH_ERR_NULL;
    ash__clear_error(s);
    if (k < 0 || k >= s->level_start[ASH_MAX_LEVEL + 1])
        return ash__fail(s, ASH_ERR_RANGE, "ash_unpin: point %d is not active (0..%d)", k, s->level_start[ASH_MAX_LEVEL + 1] - 1);
    return ash__unpin_idx(s, (size_t)s->g.active[k], "ash_unpin");
}

ASHDEF ash_result ash_pin_to_body(ash_sheet *s, int k, int body, const double offset[3])
{
    const char *call = "ash_pin_to_body";
    size_t idx;
    double off[3];
    ash_result r;
    int c, m;
    if (!s) return ASH_ERR_NULL;
    ash__clear_error(s);
    if (k < 0 || k >= s->level_start[ASH_MAX_LEVEL + 1])
        return ash__fail(s, ASH_ERR_RANGE, "%s: point %d is not active (0..%d)", call, k, s->level_start[ASH_MAX_LEVEL + 1] - 1);
    if (body < 0 || body >= s->nbodies) return ash__fail(s, ASH_ERR_RANGE, "%s: body %d is not a body (0..%d)", call, body, s->nbodies - 1);
    if ((r = ash__check_finite_arg(s, call, "offset", offset, 3)) != ASH_OK) return r;
    idx = (size_t)s->g.active[k];
    if (offset) {
        for (m = 0; m < 3; m++) off[m] = offset[m];
    } else { /* where the point is now, in the body's frame */
        const ash__body *b = &s->bodies[body];
        const ash__buf *cur = &s->g.buf[s->cur];
        double R[9], d[3];
        d[0] = cur->x[idx] - b->a.pos[0]; d[1] = cur->y[idx] - b->a.pos[1]; d[2] = cur->z[idx] - b->a.pos[2];
        ash__quat_to_R(b->a.q, R);
        ash__mat_tvec(R, d, off);
    }
    if ((r = ash__pin_idx(s, idx, NULL, NULL, call)) != ASH_OK) return r;
    c = ash__clamp_of(s, idx);
    s->clamps[c].body = body;
    for (m = 0; m < 3; m++) s->clamps[c].offset[m] = off[m];
    return ASH_OK;
}

ASHDEF ash_result ash_find_point(const ash_sheet *s, double u, double v, int *k)
{
    const ash__grid *g;
    double best = HUGE_VAL;
    int q, n;
    if (k) *k = -1;
    if (!s) return ASH_ERR_NULL;
    ash__clear_error((ash_sheet *)s);
    if (!k) return ash__fail((ash_sheet *)s, ASH_ERR_NULL, "ash_find_point: k is NULL");
    if (!(u >= 0 && u <= 1 && v >= 0 && v <= 1))
        return ash__fail((ash_sheet *)s, ASH_ERR_RANGE, "ash_find_point: (u, v) = (%g, %g) is outside [0, 1] x [0, 1]", u, v);
    g = &s->g;
    n = s->level_start[ASH_MAX_LEVEL + 1];
    for (q = 0; q < n; q++) { /* in material metres, so a long sheet's u and v weigh alike */
        int i, j;
        double du, dv, d2;
        ash__ij(g, (size_t)g->active[q], &i, &j);
        du = ((double)i / (double)(g->core_w - 1) - u) * s->desc.size_x;
        dv = ((double)j / (double)(g->core_h - 1) - v) * s->desc.size_y;
        d2 = du * du + dv * dv;
        if (d2 < best) { best = d2; *k = q; }
    }
    return ASH_OK;
}

/* >>explicit refinement ---------------------------------------------------------------- */

ASHDEF ash_result ash_refine_region(ash_sheet *s, double u0, double v0, double u1, double v1,
                                    int level)
{
    ash_result r;
    if (!s) return ASH_ERR_NULL;
    ash__clear_error(s);
    if (!ash__finite(u0) || !ash__finite(v0) || !ash__finite(u1) || !ash__finite(v1))
        return ash__fail(s, ASH_ERR_NOT_FINITE, "ash_refine_region: a bound is NaN or infinite");
    if (u0 < 0 || v0 < 0 || u1 > 1 || v1 > 1 || u0 > u1 || v0 > v1)
        return ash__fail(s, ASH_ERR_RANGE, "ash_refine_region: need 0 <= u0 <= u1 <= 1 and 0 <= v0 <= v1 <= 1");
    if (level < 0 || level > s->desc.max_level)
        return ash__fail(s, ASH_ERR_RANGE, "ash_refine_region: level %d is outside 0..max_level (%d)", level, s->desc.max_level);
    r = ash__snapshot(s);
    if (r != ASH_OK) return ash__fail(s, r, "ash_refine_region: no memory for the rollback snapshot");
    for (;;) {
        ash__grid *g = &s->g;
        ash__batch bt;
        int k, n = s->level_start[ASH_MAX_LEVEL + 1], full;
        bt.ncand = bt.nrerun = 0;
        for (k = 0; k < n; k++) {
            int i, j;
            double u, v;
            size_t idx = (size_t)g->active[k];
            if (g->level[idx] >= level) continue;
            ash__ij(g, idx, &i, &j);
            u = (double)i / (g->core_w - 1);
            v = (double)j / (g->core_h - 1);
            if (u >= u0 - 1e-12 && u <= u1 + 1e-12 && v >= v0 - 1e-12 && v <= v1 + 1e-12)
                g->work[bt.ncand++] = (int32_t)idx;
        }
        if (bt.ncand == 0) break;
        r = ash__refine_batch(s, &bt, &full);
        if (r != ASH_OK) {
            ash__rollback(s);
            return ash__fail(s, r, "ash_refine_region: %s; the sheet is unchanged", ash_result_string(r));
        }
    }
    ash__clear_undo(s);
    s->stats.active_points = s->level_start[ASH_MAX_LEVEL + 1];
    s->stats.finest_level = s->finest;
    s->stats.room = s->g.room;
    s->stats.grid_nodes = (int)s->g.core_nodes;
    return ASH_OK;
}

ASHDEF ash_result ash_set_point(ash_sheet *s, int k, const double pos[3], const double vel[3])
{
    ash__buf *b;
    size_t i;
    if (!s) return ASH_ERR_NULL;
    ash__clear_error(s);
    if (k < 0 || k >= s->level_start[ASH_MAX_LEVEL + 1])
        return ash__fail(s, ASH_ERR_RANGE, "ash_set_point: point %d is not active", k);
    if ((pos && !ash__finite3(pos)) || (vel && !ash__finite3(vel)))
        return ash__fail(s, ASH_ERR_NOT_FINITE, "ash_set_point: position or velocity is NaN or infinite");
    b = &s->g.buf[s->cur];
    i = (size_t)s->g.active[k];
    if (pos) { b->x[i] = pos[0]; b->y[i] = pos[1]; b->z[i] = pos[2]; }
    if (vel) { b->vx[i] = vel[0]; b->vy[i] = vel[1]; b->vz[i] = vel[2]; }
    return ASH_OK;
}

/* >>queries ---------------------------------------------------------------------------- */

ASHDEF ash_view ash_get_view(const ash_sheet *s)
{
    ash_view v;
    const ash__buf *b;
    memset(&v, 0, sizeof v);
    if (!s) return v;
    b = &s->g.buf[s->cur];
    v.count = s->level_start[ASH_MAX_LEVEL + 1];
    v.index = s->g.active;
    v.x = b->x; v.y = b->y; v.z = b->z; v.vx = b->vx; v.vy = b->vy; v.vz = b->vz;
    v.level = s->g.level;
    v.stride = s->g.stride; v.pad = s->g.pad; v.room = s->g.room;
    v.core_w = s->g.core_w; v.core_h = s->g.core_h;
    v.mass = s->g.mass;
    v.area = s->g.area;
    v.contact = s->g.touched;
    return v;
}

ASHDEF void ash_view_uv(const ash_view *view, int k, double *u, double *v)
{
    int idx;
    if (!view || !u || !v || k < 0 || k >= view->count || !view->index) { if (u) *u = 0; if (v) *v = 0; return; }
    idx = view->index[k];
    *u = (double)(idx % view->stride - view->pad) / (double)(view->core_w - 1);
    *v = (double)(idx / view->stride - view->pad) / (double)(view->core_h - 1);
}

ASHDEF ash_stats ash_get_stats(const ash_sheet *s)
{
    ash_stats z;
    if (s) return s->stats;
    memset(&z, 0, sizeof z);
    return z;
}
ASHDEF double ash_time(const ash_sheet *s) { return s ? s->time : 0.0; }
ASHDEF ash_desc ash_get_desc(const ash_sheet *s)
{
    ash_desc z;
    if (s) return s->desc;
    memset(&z, 0, sizeof z);
    return z;
}

/* The leaf cell of level <= room that holds lattice-unit point (fi, fj). */
static int ash__leaf_of(const ash_sheet *s, double fi, double fj, int *ci, int *cj)
{
    const ash__grid *g = &s->g;
    int sp = 1 << g->room, lev = 0;
    int i = (int)floor(fi / sp) * sp, j = (int)floor(fj / sp) * sp;
    if (i > g->core_w - 1 - sp) i = g->core_w - 1 - sp;
    if (j > g->core_h - 1 - sp) j = g->core_h - 1 - sp;
    while (lev < g->room) {
        int h = sp / 2;
        if (!ash__active(g, ash__idx(g, i + h, j + h))) break;
        if (fi >= i + h) i += h;
        if (fj >= j + h) j += h;
        sp = h;
        lev++;
    }
    *ci = i; *cj = j;
    return lev;
}

ASHDEF ash_result ash_sample(const ash_sheet *s, double u, double v, double pos[3], double vel[3])
{
    const ash__grid *g;
    double fi, fj, a, b, c[4][6];
    int i, j, lev, sp, k, ci[4], cj[4];
    if (!s || !pos) return ASH_ERR_NULL;
    if (!(u >= 0 && u <= 1 && v >= 0 && v <= 1)) return ASH_ERR_RANGE;
    g = &s->g;
    fi = u * (g->core_w - 1);
    fj = v * (g->core_h - 1);
    lev = ash__leaf_of(s, fi, fj, &i, &j);
    sp = 1 << (g->room - lev);
    ash__cell_corners(i, j, sp, ci, cj);
    for (k = 0; k < 4; k++) ash__state_at(s, &g->buf[s->cur], ci[k], cj[k], c[k]);
    a = (fi - i) / sp;
    b = (fj - j) / sp;
    for (k = 0; k < 3; k++) {
        pos[k] = (1 - a) * (1 - b) * c[0][k] + a * (1 - b) * c[1][k] + a * b * c[2][k] + (1 - a) * b * c[3][k];
        if (vel)
            vel[k] = (1 - a) * (1 - b) * c[0][k + 3] + a * (1 - b) * c[1][k + 3] + a * b * c[2][k + 3] +
                     (1 - a) * b * c[3][k + 3];
    }
    return ASH_OK;
}

ASHDEF double ash_total_mass(const ash_sheet *s)
{
    long double m = 0;
    int k;
    if (!s) return 0.0;
    for (k = 0; k < s->level_start[ASH_MAX_LEVEL + 1]; k++) m += s->g.mass[s->g.active[k]];
    return (double)m;
}

ASHDEF void ash_momentum(const ash_sheet *s, double p[3])
{
    const ash__buf *b;
    long double q[3] = {0, 0, 0};
    int k;
    if (!p) return;
    p[0] = p[1] = p[2] = 0;
    if (!s) return;
    b = &s->g.buf[s->cur];
    for (k = 0; k < s->level_start[ASH_MAX_LEVEL + 1]; k++) {
        size_t i = (size_t)s->g.active[k];
        q[0] += (long double)s->g.mass[i] * b->vx[i];
        q[1] += (long double)s->g.mass[i] * b->vy[i];
        q[2] += (long double)s->g.mass[i] * b->vz[i];
    }
    p[0] = (double)q[0]; p[1] = (double)q[1]; p[2] = (double)q[2];
}

ASHDEF double ash_bending_energy(const ash_sheet *s)
{
    return s && s->bend ? ash__bend_energy(s, s->bend, &s->g.buf[s->cur]) : 0.0;
}

ASHDEF void ash_energy(const ash_sheet *s, double *kinetic, double *gravity, double *elastic)
{
    const ash__grid *g;
    const ash__buf *b;
    long double ke = 0, pe = 0, ee = 0;
    int k, d;
    if (kinetic) *kinetic = 0;
    if (gravity) *gravity = 0;
    if (elastic) *elastic = 0;
    if (!s) return;
    g = &s->g;
    b = &g->buf[s->cur];
    for (k = 0; k < s->level_start[ASH_MAX_LEVEL + 1]; k++) {
        size_t i = (size_t)g->active[k];
        int lev = g->level[i];
        double m = g->mass[i];
        ke += 0.5L * m * ((long double)b->vx[i] * b->vx[i] + (long double)b->vy[i] * b->vy[i] +
                          (long double)b->vz[i] * b->vz[i]);
        pe -= (long double)m * (s->desc.gravity[0] * b->x[i] + s->desc.gravity[1] * b->y[i] +
                                s->desc.gravity[2] * b->z[i]);
        for (d = 0; d < ASH__DIRS; d++) {
            double q[6], dx, dy, dz, ext;
            if (!ash__neighbour(s, b, i, lev, d, q)) continue;
            dx = q[0] - b->x[i]; dy = q[1] - b->y[i]; dz = q[2] - b->z[i];
            ext = sqrt(dx * dx + dy * dy + dz * dz) - s->rest[lev][d];
            ee += 0.25L * s->k[lev] * ext * ext;
        }
    }
    if (s->desc.rule == ASH_RULE_CONSISTENT) ee = ash__spring_energy((ash_sheet *)s); /* each spring once */
    if (s->bend) ee += ash__bend_energy(s, s->bend, b);
    if (kinetic) *kinetic = (double)ke;
    if (gravity) *gravity = (double)pe;
    if (elastic) *elastic = (double)ee;
}

ASHDEF double ash_max_crease_angle(const ash_sheet *s)
{
    double worst = 0;
    int k;
    if (!s) return 0.0;
    for (k = 0; k < s->level_start[ASH_MAX_LEVEL + 1]; k++) {
        size_t i = (size_t)s->g.active[k];
        double a = ash__crease_angle(s, &s->g.buf[s->cur], i, s->g.level[i]);
        if (a > worst) worst = a;
    }
    return worst;
}

ASHDEF double ash_point_crease_angle(const ash_sheet *s, int k, double *tolerance)
{
    size_t i;
    if (tolerance) *tolerance = 0;
    if (!s || k < 0 || k >= s->level_start[ASH_MAX_LEVEL + 1]) return 0.0;
    i = (size_t)s->g.active[k];
    if (tolerance) *tolerance = ash__level_tolerance(s, s->desc.split_angle, s->g.level[i]);
    return ash__crease_angle(s, &s->g.buf[s->cur], i, s->g.level[i]);
}

static uint64_t ash__fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *c = (const unsigned char *)p;
    size_t k;
    for (k = 0; k < n; k++) { h ^= c[k]; h *= 1099511628211ull; }
    return h;
}

ASHDEF uint64_t ash_state_hash(const ash_sheet *s)
{
    const ash__grid *g;
    const ash__buf *b;
    uint64_t h = 1469598103934665603ull;
    int k, c;
    if (!s) return 0;
    g = &s->g;
    b = &g->buf[s->cur];
    for (k = 0; k < s->level_start[ASH_MAX_LEVEL + 1]; k++) {
        size_t i = (size_t)g->active[k];
        int ii, jj, sh = ASH_MAX_LEVEL - g->room;
        int32_t key[2];
        uint8_t lev = g->level[i], fl = (uint8_t)(g->flags[i] & ASH__FLAG_CLAMPED);
        ash_real st[7];
        ash__ij(g, i, &ii, &jj);
        key[0] = ii << sh; key[1] = jj << sh; /* room-independent coordinates */
        st[0] = b->x[i]; st[1] = b->y[i]; st[2] = b->z[i];
        st[3] = b->vx[i]; st[4] = b->vy[i]; st[5] = b->vz[i]; st[6] = g->mass[i];
        h = ash__fnv(h, key, sizeof key);
        h = ash__fnv(h, &lev, 1);
        h = ash__fnv(h, &fl, 1);
        h = ash__fnv(h, st, sizeof st);
        if (s->desc.coarsen) { /* the calm counts decide future removals */
            h = ash__fnv(h, &g->calm[i], sizeof g->calm[i]);
            h = ash__fnv(h, &g->calm_lv[i], 1);
            h = ash__fnv(h, &g->strikes[i], 1);
        }
    }
    for (c = 0; c < s->nclamps; c++) {
        int ij[2];
        ash__pin_key(&s->clamps[c], ij);
        h = ash__fnv(h, &ij[0], sizeof(int));
        h = ash__fnv(h, &ij[1], sizeof(int));
        h = ash__fnv(h, s->clamps[c].anchor, sizeof s->clamps[c].anchor);
        if (s->clamps[c].body >= 0) { /* only pins on bodies: the hashes of other pins stay */
            h = ash__fnv(h, &s->clamps[c].body, sizeof(int));
            h = ash__fnv(h, s->clamps[c].offset, sizeof s->clamps[c].offset);
        }
    }
    for (c = 0; c < s->nbodies; c++) h = ash__fnv(h, &s->bodies[c].a, sizeof s->bodies[c].a);
    h = ash__fnv(h, &s->time, sizeof s->time);
    return h;
}

/* >>mesh ------------------------------------------------------------------------------- */

/* Where a mesh goes: strided float arrays (any but positions may be NULL). */
typedef struct ash__mesh_out {
    float *pos, *nrm, *uv;
    uint8_t *lev;
    uint32_t *idx;
    int ps, ns, us; /* floats between vertices */
} ash__mesh_out;

typedef struct ash__mesh_ctx {
    int32_t *vid;       /* grid index -> vertex, -1 if none (the grid's mesh_vid) */
    int nverts, ntris, ncentres;
    int emit;           /* 0: count, 1: write into out */
    ash__mesh_out out;
    int32_t *ring;      /* boundary of one leaf (the grid's work: at least 4 (2^room + 1)^2 / 4) */
    int32_t *node_of;   /* optional, emit: vertex -> grid index (self-collision, >>self) */
    int32_t *centre_of; /* optional, emit: a fan centre's 4 corner vertices, 4 per centre */
} ash__mesh_ctx;

/* Collects the vertices on the boundary of leaf (i, j, lev) counter-clockwise from (i, j). */
static int ash__leaf_ring(ash_sheet *s, ash__mesh_ctx *c, int i, int j, int lev)
{
    const ash__grid *g = &s->g;
    int sp = 1 << (g->room - lev), n = 0, e, t;
    static const int ex[4] = {1, 0, -1, 0}, ey[4] = {0, 1, 0, -1};
    int pi = i, pj = j;
    for (e = 0; e < 4; e++) {
        for (t = 0; t < sp; t++) {
            int32_t v = c->vid[ash__idx(g, pi, pj)];
            if (v >= 0) c->ring[n++] = v;
            pi += ex[e]; pj += ey[e];
        }
    }
    return n;
}

static void ash__mesh_put(const ash__mesh_out *o, int v, const float p[3], float u, float w, int level)
{
    int m;
    if (o->pos) for (m = 0; m < 3; m++) o->pos[(size_t)v * (size_t)o->ps + (size_t)m] = p[m];
    if (o->uv) { o->uv[(size_t)v * (size_t)o->us] = u; o->uv[(size_t)v * (size_t)o->us + 1] = w; }
    if (o->lev) o->lev[v] = (uint8_t)level;
}

static void ash__mesh_vertex(ash_sheet *s, ash__mesh_ctx *c, int i, int j, int lev)
{
    const ash__grid *g = &s->g;
    size_t idx = ash__idx(g, i, j);
    double st[6];
    float p[3];
    int v;
    if (c->vid[idx] >= 0) return;
    v = c->nverts++;
    c->vid[idx] = v;
    if (!c->emit) return;
    if (c->node_of) c->node_of[v] = (int32_t)idx;
    p[0] = p[1] = p[2] = 0;
    if (c->out.pos) { /* self-collision's walk wants the topology only */
        ash__state_at(s, &g->buf[s->cur], i, j, st);
        p[0] = (float)st[0]; p[1] = (float)st[1]; p[2] = (float)st[2];
    }
    ash__mesh_put(&c->out, v, p, (float)i / (float)(g->core_w - 1), (float)j / (float)(g->core_h - 1),
                  ash__active(g, idx) ? g->level[idx] : lev);
}

static void ash__mesh_mark(ash_sheet *s, void *ctx, int i, int j, int lev)
{
    int ci[4], cj[4], k;
    ash__cell_corners(i, j, 1 << (s->g.room - lev), ci, cj);
    for (k = 0; k < 4; k++) ash__mesh_vertex(s, (ash__mesh_ctx *)ctx, ci[k], cj[k], lev);
}

static void ash__mesh_tri(ash__mesh_ctx *c, int a, int b, int d)
{
    if (c->emit) {
        uint32_t *t = c->out.idx + 3 * (size_t)c->ntris;
        t[0] = (uint32_t)a; t[1] = (uint32_t)b; t[2] = (uint32_t)d;
    }
    c->ntris++;
}

static void ash__mesh_leaf(ash_sheet *s, void *ctx, int i, int j, int lev)
{
    ash__mesh_ctx *c = (ash__mesh_ctx *)ctx;
    int n = ash__leaf_ring(s, c, i, j, lev), k;
    if (n == 4) {
        ash__mesh_tri(c, c->ring[0], c->ring[1], c->ring[2]);
        ash__mesh_tri(c, c->ring[0], c->ring[2], c->ring[3]);
        return;
    }
    {
        /* a finer neighbour put points on this leaf's edges: fan around the middle of the
           diagonal that cuts a leaf of 4 vertices, so the fan lies on the two triangles the
           leaf had before its neighbour refined (no vertex sits on another triangle's edge,
           and a refinement does not move the surface: >>self relies on it) */
        int ctr = c->nverts + c->ncentres;
        if (c->emit) {
            const ash__grid *g = &s->g;
            const ash__mesh_out *o = &c->out;
            int sp = 1 << (g->room - lev), m, q, ci[4], cj[4];
            float p[3] = {0, 0, 0};
            ash__cell_corners(i, j, sp, ci, cj);
            for (q = 0; q < 4; q++) {
                size_t corner = (size_t)c->vid[ash__idx(g, ci[q], cj[q])];
                if (q % 2 == 0 && o->pos)
                    for (m = 0; m < 3; m++) p[m] += 0.5f * o->pos[corner * (size_t)o->ps + (size_t)m];
                if (c->centre_of) c->centre_of[4 * (size_t)c->ncentres + (size_t)q] = (int32_t)corner;
            }
            ash__mesh_put(o, ctr, p, ((float)i + 0.5f * (float)sp) / (float)(g->core_w - 1),
                          ((float)j + 0.5f * (float)sp) / (float)(g->core_h - 1), lev);
        }
        c->ncentres++;
        for (k = 0; k < n; k++) ash__mesh_tri(c, ctr, c->ring[k], c->ring[(k + 1) % n]);
    }
}

static void ash__mesh_normals(const ash__mesh_out *o, int nv, int nt)
{
    int t, v, k, q;
    size_t ps = (size_t)o->ps, ns = (size_t)o->ns;
    for (v = 0; v < nv; v++) for (k = 0; k < 3; k++) o->nrm[(size_t)v * ns + (size_t)k] = 0;
    for (t = 0; t < nt; t++) {
        const uint32_t *ix = o->idx + 3 * (size_t)t;
        const float *a = o->pos + ix[0] * ps, *b = o->pos + ix[1] * ps, *c = o->pos + ix[2] * ps;
        double e1[3], e2[3], n[3];
        for (k = 0; k < 3; k++) { e1[k] = b[k] - a[k]; e2[k] = c[k] - a[k]; }
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        for (q = 0; q < 3; q++)
            for (k = 0; k < 3; k++) o->nrm[ix[q] * ns + (size_t)k] += (float)n[k];
    }
    for (v = 0; v < nv; v++) {
        float *n = o->nrm + (size_t)v * ns;
        double len = sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]);
        if (len > 0) { n[0] = (float)(n[0] / len); n[1] = (float)(n[1] / len); n[2] = (float)(n[2] / len); }
        else { n[0] = 0; n[1] = 0; n[2] = 1; }
    }
}

/* One walk over the leaves: counts (emit 0) or writes (emit 1) the mesh. */
static void ash__mesh_walk(ash_sheet *s, ash__mesh_ctx *c)
{
    size_t k;
    for (k = 0; k < s->g.nodes; k++) c->vid[k] = -1;
    c->nverts = c->ntris = c->ncentres = 0;
    ash__walk_leaves(s, c, ash__mesh_mark);
    ash__walk_leaves(s, c, ash__mesh_leaf);
}

/* A mesh walk on the grid's scratch: no allocation. */
static void ash__mesh_init(ash_sheet *s, ash__mesh_ctx *c)
{
    memset(c, 0, sizeof *c);
    c->vid = s->g.mesh_vid;
    c->ring = s->g.work;
}

static void ash__mesh_emit(ash_sheet *s, ash__mesh_ctx *c)
{
    c->emit = 1;
    ash__mesh_walk(s, c);
    if (c->out.nrm) ash__mesh_normals(&c->out, c->nverts + c->ncentres, c->ntris);
}

ASHDEF void ash_mesh_free(const ash_sheet *s, ash_mesh *m)
{
    size_t nv, nt;
    if (!s || !m) return;
    nv = (size_t)m->vertex_count;
    nt = (size_t)m->triangle_count;
    ash__free(&s->al, m->positions, sizeof(float) * 3 * nv);
    ash__free(&s->al, m->normals, sizeof(float) * 3 * nv);
    ash__free(&s->al, m->uvs, sizeof(float) * 2 * nv);
    ash__free(&s->al, m->levels, nv);
    ash__free(&s->al, m->indices, sizeof(uint32_t) * 3 * nt);
    memset(m, 0, sizeof *m);
}

ASHDEF ash_result ash_get_mesh(const ash_sheet *cs, ash_mesh *out)
{
    ash_sheet *s = (ash_sheet *)cs; /* the walk writes only the grid's mesh scratch */
    ash__mesh_ctx c;
    if (!s || !out) return ASH_ERR_NULL;
    ash__clear_error(s);
    memset(out, 0, sizeof *out);
    ash__mesh_init(s, &c);
    ash__mesh_walk(s, &c);
    out->vertex_count = c.nverts + c.ncentres;
    out->triangle_count = c.ntris;
    out->positions = (float *)ash__alloc(&s->al, sizeof(float) * 3 * (size_t)out->vertex_count);
    out->normals = (float *)ash__alloc(&s->al, sizeof(float) * 3 * (size_t)out->vertex_count);
    out->uvs = (float *)ash__alloc(&s->al, sizeof(float) * 2 * (size_t)out->vertex_count);
    out->levels = (uint8_t *)ash__alloc(&s->al, (size_t)out->vertex_count);
    out->indices = (uint32_t *)ash__alloc(&s->al, sizeof(uint32_t) * 3 * (size_t)out->triangle_count);
    if (!out->positions || !out->normals || !out->uvs || !out->levels || !out->indices) {
        ash_mesh_free(s, out);
        return ash__fail(s, ASH_ERR_NOMEM, "ash_get_mesh: out of memory");
    }
    c.out.pos = out->positions; c.out.nrm = out->normals; c.out.uv = out->uvs;
    c.out.lev = out->levels; c.out.idx = out->indices;
    c.out.ps = c.out.ns = 3; c.out.us = 2;
    ash__mesh_emit(s, &c);
    return ASH_OK;
}

ASHDEF ash_result ash_get_mesh_into(const ash_sheet *cs, ash_mesh_buffers *b)
{
    ash_sheet *s = (ash_sheet *)cs;
    ash__mesh_ctx c;
    if (!s) return ASH_ERR_NULL;
    ash__clear_error(s);
    if (!b) return ash__fail(s, ASH_ERR_NULL, "ash_get_mesh_into: buffers is NULL");
    if (!b->positions || !b->indices)
        return ash__fail(s, ASH_ERR_NULL, "ash_get_mesh_into: buffers->%s is NULL", b->positions ? "indices" : "positions");
    if (b->stride != 0 && b->stride < 3)
        return ash__fail(s, ASH_ERR_RANGE, "ash_get_mesh_into: buffers->stride must be 0 or >= 3 floats (got %d)", b->stride);
    ash__mesh_init(s, &c);
    ash__mesh_walk(s, &c);
    b->vertex_count = c.nverts + c.ncentres;
    b->triangle_count = c.ntris;
    if (b->vertex_capacity < b->vertex_count || b->triangle_capacity < b->triangle_count)
        return ash__fail(s, ASH_ERR_RANGE, "ash_get_mesh_into: the mesh needs %d vertices and %d triangles, buffers->vertex_capacity "
                         "is %d and triangle_capacity %d", b->vertex_count, b->triangle_count, b->vertex_capacity, b->triangle_capacity);
    c.out.pos = b->positions; c.out.nrm = b->normals; c.out.uv = b->uvs;
    c.out.lev = b->levels; c.out.idx = b->indices;
    c.out.ps = c.out.ns = b->stride ? b->stride : 3;
    c.out.us = b->stride ? b->stride : 2;
    ash__mesh_emit(s, &c);
    return ASH_OK;
}

ASHDEF ash_result ash_mesh_capacity(const ash_desc *d, int *max_vertices, int *max_triangles)
{
    double w, h;
    if (!d || ash_desc_check(d, NULL, 0) != ASH_OK) return ASH_ERR_RANGE;
    w = (double)(d->nx - 1) * ldexp(1.0, d->max_level);
    h = (double)(d->ny - 1) * ldexp(1.0, d->max_level);
    if ((w + 1) * (h + 1) > 2147483647.0 || 2 * w * h > 2147483647.0) return ASH_ERR_RANGE;
    if (max_vertices) *max_vertices = (int)((w + 1) * (h + 1));
    if (max_triangles) *max_triangles = (int)(2 * w * h);
    return ASH_OK;
}

ASHDEF uint64_t ash_mesh_topology(const ash_sheet *s)
{
    uint64_t h = 1469598103934665603ull;
    int k;
    if (!s) return 0;
    for (k = 0; k < s->level_start[ASH_MAX_LEVEL + 1]; k++) {
        size_t i = (size_t)s->g.active[k];
        int ii, jj, sh = ASH_MAX_LEVEL - s->g.room;
        int32_t key[2];
        uint8_t lev = s->g.level[i];
        ash__ij(&s->g, i, &ii, &jj);
        key[0] = ii << sh; key[1] = jj << sh; /* room-independent, as ash_state_hash's */
        h = ash__fnv(h, key, sizeof key);
        h = ash__fnv(h, &lev, 1);
    }
    return h ? h : 1;
}

typedef struct ash__cells_ctx { uint8_t *out; int w; } ash__cells_ctx;

static void ash__cells_leaf(ash_sheet *s, void *ctx, int i, int j, int lev)
{
    ash__cells_ctx *c = (ash__cells_ctx *)ctx;
    int sp = 1 << (s->g.room - lev), a, b;
    for (b = 0; b < sp; b++)
        for (a = 0; a < sp; a++) c->out[(size_t)(j + b) * (size_t)c->w + (size_t)(i + a)] = (uint8_t)lev;
}

ASHDEF ash_result ash_get_cell_levels(const ash_sheet *cs, uint8_t *out, size_t cap, int *w, int *h)
{
    ash_sheet *s = (ash_sheet *)cs;
    ash__cells_ctx c;
    if (!s || !w || !h) return ASH_ERR_NULL;
    ash__clear_error(s);
    *w = s->g.core_w - 1;
    *h = s->g.core_h - 1;
    if (!out) return ASH_OK;
    if (cap < (size_t)*w * (size_t)*h) return ash__fail(s, ASH_ERR_RANGE, "ash_get_cell_levels: need %d x %d bytes", *w, *h);
    c.out = out;
    c.w = *w;
    ash__walk_leaves(s, &c, ash__cells_leaf);
    return ASH_OK;
}

ASHDEF size_t ash_get_springs(const ash_sheet *s, ash_spring *out, size_t cap)
{
    const ash__grid *g;
    size_t n = 0;
    int k, d;
    if (!s) return 0;
    g = &s->g;
    for (k = 0; k < s->level_start[ASH_MAX_LEVEL + 1]; k++) {
        size_t idx = (size_t)g->active[k];
        int lev = g->level[idx], i, j, sp = 1 << (g->room - lev);
        ash__ij(g, idx, &i, &j);
        for (d = 0; d < ASH__DIRS; d++) {
            size_t q = (size_t)((ptrdiff_t)idx + s->off[lev][d]);
            /* a spring between two masses of one level is listed once, from its lower end */
            if (g->level[q] == ASH__OUTSIDE) continue;
            if (g->level[q] == lev && (ash__dy[d] < 0 || (ash__dy[d] == 0 && ash__dx[d] < 0))) continue;
            if (out && n < cap) {
                out[n].u0 = (float)i / (float)(g->core_w - 1);
                out[n].v0 = (float)j / (float)(g->core_h - 1);
                out[n].u1 = (float)(i + ash__dx[d] * sp) / (float)(g->core_w - 1);
                out[n].v1 = (float)(j + ash__dy[d] * sp) / (float)(g->core_h - 1);
                out[n].level = (uint8_t)lev;
            }
            n++;
        }
    }
    return n;
}

/* >>self ------------------------------------------------------------------------------- */

/* Self-collision (desc.self_collision). The layers of a sheet keep desc.thickness apart and
   never pass through each other. It runs once per interval (desc.self_passes times a step at
   level-0 sub-step ends under the explicit integrators, after each step of implicit Euler) on
   the surface ash_get_mesh returns, each of whose vertices is a mix of masses (a virtual
   corner, a fan centre). The positions at the interval's start (x0) and end (x1) give every
   vertex a straight path; a mass born during the interval starts where the coarse surface had
   its point.
     1. Proximity (Bridson, Fedkiw and Anderson 2002). A vertex over a triangle's inside nearer
        than the thickness, or two edges nearest at inner points, are pushed out to the
        thickness on the side they were on at x0, with no approach left; a pair a little
        farther keeps only the approach that brings it to the thickness by the next pass, so
        a layer resting on another stays in contact. Coulomb friction (desc.self_friction)
        takes off sliding up to mu times the normal impulse, the push counted as the speed it
        stands for. Pairs closer than 2 thicknesses along the sheet are neighbours, not
        layers: no fold of that thickness brings them nearer in space.
     2. Continuous collision. Every vertex-triangle and edge-edge pair that shares no vertex is
        tested along its paths (the roots of the cubic of coplanarity); a pair that meets has
        its relative normal displacement removed. A few Gauss-Seidel sweeps.
     3. Impact zones (Provot 1997, as Bridson et al. use them). What still meets merges its
        masses into zones that move rigidly by translation over the interval (the mass-weighted
        mean displacement and velocity), the zones growing until nothing meets; if they never
        stop meeting, every mass goes back to x0. As x1 is reached from x0 along paths on
        which no pair meets, an x0 without crossings gives an x1 without crossings.
   Every response is an impulse between the two sides of a pair, shared among the masses
   behind its vertices by weight over mass (a pinned mass takes none; the whole impulse shrinks
   where a mass would move more than ASH__SELF_LEVER times the pair), so linear momentum is
   kept to round-off; a zone keeps its linear momentum and loses its rotation. Broad phase: a
   hashed grid of the triangles' path bounds; a sweep after the first of its kind tests only
   triangles whose masses the last one moved. Coarsening keeps every patch whose points came
   within 1.5 thicknesses of another layer in the step. */

/* Pairs nearer than this many thicknesses are found (the broad phase's margin) and marked
   as layers near each other; those nearer than one are pushed apart. */
#define ASH__SELF_REACH 1.5
/* No mass moves more than this many times its pair's correction (ash__self_apply). */
#define ASH__SELF_LEVER 2.0

/* Scratch of the pass, one row each: X(type, name, per). Grown on demand, kept for the next
   pass, freed with the sheet. */
#define ASH__SELF_ARRAYS(X) \
    X(int32_t,  start_ij,  2) /* interval start: active masses' (i, j) at ASH_MAX_LEVEL */ \
    X(double,   start_x,   3) /* and their positions */ \
    X(uint32_t, seen,      1) /* grid node: the pass's stamp if it is in the start list */ \
    X(int32_t,  start_of,  1) /* grid node: its row in the start list */ \
    X(int32_t,  mid,       1) /* grid node: its mass k (active nodes) */ \
    X(double,   mx0,       3) /* mass k: position at the start */ \
    X(double,   minv,      1) /* mass k: 1 / mass, 0 if pinned */ \
    X(int32_t,  zone,      1) /* mass k: impact zone (union-find parent), -1 none */ \
    X(double,   zsum,      8) /* mass k as a zone's root: its sums (ash__self_move_zones) */ \
    X(int32_t,  moved,     1) /* mass k: the last sweep that moved it */ \
    X(uint8_t,  live,      1) /* triangle: a vertex's mass moved in the last sweep */ \
    X(int32_t,  node_of,   1) /* vertex: grid node (fan centres: unused) */ \
    X(int32_t,  centre_of, 4) /* fan centre: its 4 corner vertices */ \
    X(float,    fuv,       2) /* vertex: material coordinates in [0, 1] */ \
    X(int32_t,  mix_start, 1) /* vertex: first of its masses in mix_k / mix_w (nv + 1) */ \
    X(int32_t,  mix_k,     1) \
    X(double,   mix_w,     1) \
    X(double,   v0,        3) /* vertex: position at the start */ \
    X(double,   v1,        3) /* vertex: position now (ash__self_refresh) */ \
    X(uint32_t, tri,       3) /* triangles, as ash_get_mesh's */ \
    X(uint8_t,  own,       1) /* triangle: bit k owns vertex k, bit 3 + k edge (k, k + 1) */ \
    X(int32_t,  vown,      1) /* vertex: the first triangle that has it */ \
    X(uint64_t, ekey,      1) /* edge hash: (lower vertex + 1) << 32 | upper vertex, 0 empty */ \
    X(double,   box,       6) /* triangle: bounds of its paths */ \
    X(int32_t,  clo,       3) /* triangle: lowest broad-phase cell */ \
    X(int32_t,  chi,       3) /* and highest */ \
    X(uint64_t, ecell,     1) /* broad phase entry: its cell */ \
    X(int32_t,  etri,      1) /* and triangle, bucketed */ \
    X(int32_t,  bstart,    1) /* bucket -> first entry (nbuckets + 1) */ \
    X(uint64_t, tcell,     1) /* entries before bucketing */ \
    X(int32_t,  ttri,      1)

typedef struct ash__self {
#define ASH__SELF_FIELD(type, name, per) type *name; size_t cap_##name;
    ASH__SELF_ARRAYS(ASH__SELF_FIELD)
#undef ASH__SELF_FIELD
    int nstart, nm, nv, nverts, nt, nbuckets;
    int32_t sweep;          /* sweeps of this pass; moved[k] == sweep - 1: k moved in the last one */
    int unanswered;         /* pairs the continuous sweeps found meeting and could not answer */
    uint32_t stamp;
    double cell, lo[3], dt, th;
} ash__self;

static void ash__self_free(ash_sheet *s)
{
    ash__self *S = s->self;
    if (!S) return;
#define ASH__SELF_FREE(type, name, per) ash__free(&s->al, S->name, sizeof(type) * (per) * S->cap_##name);
    ASH__SELF_ARRAYS(ASH__SELF_FREE)
#undef ASH__SELF_FREE
    ash__free(&s->al, S, sizeof *S);
    s->self = NULL;
}

#define ASH__SELF_RESERVE(S, name, n, keep) \
    ash__grow(&s->al, (void **)&(S)->name, &(S)->cap_##name, (size_t)(n), sizeof(*(S)->name), (size_t)(keep))

static ash_result ash__self_get(ash_sheet *s)
{
    if (s->self) return ASH_OK;
    s->self = (ash__self *)ash__alloc(&s->al, sizeof *s->self);
    if (!s->self) return ASH_ERR_NOMEM;
    memset(s->self, 0, sizeof *s->self);
    return ASH_OK;
}

/* The start of an interval: the active masses, where they are. */
static ash_result ash__self_begin(ash_sheet *s)
{
    const ash__grid *g = &s->g;
    const ash__buf *b = &g->buf[s->cur];
    int k, n = s->level_start[ASH_MAX_LEVEL + 1], sh = ASH_MAX_LEVEL - g->room;
    ash__self *S;
    if (ash__self_get(s) != ASH_OK) return ASH_ERR_NOMEM;
    S = s->self;
    S->nstart = 0; /* a failed grow leaves an empty list, never a stale one */
    if (ASH__SELF_RESERVE(S, start_ij, 2 * (size_t)n, 0) || ASH__SELF_RESERVE(S, start_x, 3 * (size_t)n, 0))
        return ASH_ERR_NOMEM;
    for (k = 0; k < n; k++) {
        size_t idx = (size_t)g->active[k];
        int i, j;
        ash__ij(g, idx, &i, &j);
        S->start_ij[2 * k] = i << sh; S->start_ij[2 * k + 1] = j << sh;
        S->start_x[3 * k] = b->x[idx]; S->start_x[3 * k + 1] = b->y[idx]; S->start_x[3 * k + 2] = b->z[idx];
    }
    S->nstart = n;
    return ASH_OK;
}

/* Position of lattice point (i, j) at the interval's start: a mass of the start list where it
   was; any other point on the surface as it was: an edge midpoint between its ends, a cell
   centre midway along the cell's diagonal from its lower-left to its upper-right corner (the
   diagonal that cuts the leaf into its two triangles). So a mass born during the interval
   starts on the start's triangles, and the refined surface at the start is the coarse one;
   the path from there to where the hanging-node rule put it is swept like any motion. Level 0
   is always in the list, so this ends. */
static void ash__self_x0_at(const ash_sheet *s, int i, int j, double out[3])
{
    const ash__self *S = s->self;
    size_t idx = ash__idx(&s->g, i, j);
    int n, k, pi[4], pj[4];
    if (ash__active(&s->g, idx) && S->seen[idx] == S->stamp) {
        const double *x = S->start_x + 3 * (size_t)S->start_of[idx];
        out[0] = x[0]; out[1] = x[1]; out[2] = x[2];
        return;
    }
    n = ash__parents(&s->g, i, j, pi, pj);
    out[0] = out[1] = out[2] = 0;
    for (k = 0; k < n; k += n / 2) {
        double p[3];
        ash__self_x0_at(s, pi[k], pj[k], p);
        out[0] += 0.5 * p[0]; out[1] += 0.5 * p[1]; out[2] += 0.5 * p[2];
    }
}

/* The masses: their start positions and inverse masses. */
static ash_result ash__self_masses(ash_sheet *s)
{
    const ash__grid *g = &s->g;
    ash__self *S = s->self;
    int k, sh = ASH_MAX_LEVEL - g->room, nm = s->level_start[ASH_MAX_LEVEL + 1];
    size_t seen_cap = S->cap_seen;
    if (ASH__SELF_RESERVE(S, seen, g->nodes, 0)) return ASH_ERR_NOMEM;
    if (S->cap_seen != seen_cap) { /* a new array: no node may look seen */
        memset(S->seen, 0, sizeof(uint32_t) * S->cap_seen);
        S->stamp = 0;
    }
    if (ASH__SELF_RESERVE(S, start_of, g->nodes, 0) ||
        ASH__SELF_RESERVE(S, mid, g->nodes, 0) || ASH__SELF_RESERVE(S, mx0, 3 * (size_t)nm, 0) ||
        ASH__SELF_RESERVE(S, minv, nm, 0) || ASH__SELF_RESERVE(S, zone, nm, 0) ||
        ASH__SELF_RESERVE(S, zsum, 8 * (size_t)nm, 0) || ASH__SELF_RESERVE(S, moved, nm, 0))
        return ASH_ERR_NOMEM;
    if (++S->stamp == 0) { /* the stamp wrapped: no node may look seen */
        memset(S->seen, 0, sizeof(uint32_t) * S->cap_seen);
        S->stamp = 1;
    }
    for (k = 0; k < S->nstart; k++) {
        size_t idx = ash__idx(g, S->start_ij[2 * k] >> sh, S->start_ij[2 * k + 1] >> sh);
        S->seen[idx] = S->stamp;
        S->start_of[idx] = k;
    }
    S->nm = nm;
    for (k = 0; k < nm; k++) {
        size_t idx = (size_t)g->active[k];
        int i, j;
        ash__ij(g, idx, &i, &j);
        S->mid[idx] = k;
        ash__self_x0_at(s, i, j, S->mx0 + 3 * k);
        S->minv[k] = (g->flags[idx] & ASH__FLAG_CLAMPED) || !(g->mass[idx] > 0) ? 0.0 : 1.0 / g->mass[idx];
        S->zone[k] = -1;
        S->moved[k] = -1;
    }
    S->sweep = 0;
    return ASH_OK;
}

static ash_result ash__self_push_mix(ash__self *S, ash_sheet *s, int *nmix, int32_t k, double w)
{
    int q;
    for (q = S->mix_start[S->nv]; q < *nmix; q++)
        if (S->mix_k[q] == k) { S->mix_w[q] += w; return ASH_OK; }
    if (ASH__SELF_RESERVE(S, mix_k, *nmix + 1, *nmix) || ASH__SELF_RESERVE(S, mix_w, *nmix + 1, *nmix))
        return ASH_ERR_NOMEM;
    S->mix_k[*nmix] = k;
    S->mix_w[*nmix] = w;
    (*nmix)++;
    return ASH_OK;
}

/* The surface: ash_get_mesh's triangles, each vertex's masses and start position. */
static ash_result ash__self_surface(ash_sheet *s)
{
    ash__self *S = s->self;
    ash__mesh_ctx c;
    int v, q, m, nv, nmix = 0;
    ash__mesh_init(s, &c);
    ash__mesh_walk(s, &c);
    S->nverts = c.nverts;
    S->nv = c.nverts + c.ncentres;
    S->nt = c.ntris;
    if (ASH__SELF_RESERVE(S, node_of, S->nv, 0) || ASH__SELF_RESERVE(S, centre_of, 4 * (size_t)c.ncentres + 4, 0) ||
        ASH__SELF_RESERVE(S, fuv, 2 * (size_t)S->nv, 0) ||
        ASH__SELF_RESERVE(S, mix_start, (size_t)S->nv + 1, 0) || ASH__SELF_RESERVE(S, v0, 3 * (size_t)S->nv, 0) ||
        ASH__SELF_RESERVE(S, tri, 3 * (size_t)S->nt, 0))
        return ASH_ERR_NOMEM;
    c.out.uv = S->fuv; c.out.idx = S->tri; /* no positions: the vertices' come from their masses */
    c.out.us = 2;
    c.node_of = S->node_of;
    c.centre_of = S->centre_of;
    ash__mesh_emit(s, &c);
    nv = S->nv;
    for (v = 0; v < nv; v++) {
        ash__mix mx;
        double *x0 = S->v0 + 3 * (size_t)v;
        S->mix_start[v] = nmix;
        S->nv = v; /* ash__self_push_mix merges within vertex v's entries */
        mx.n = 0;
        if (v < S->nverts) {
            ash__mix_of(s, (size_t)S->node_of[v], &mx);
            for (q = 0; q < mx.n; q++)
                if (ash__self_push_mix(S, s, &nmix, S->mid[mx.idx[q]], mx.w[q])) return ASH_ERR_NOMEM;
        } else {
            for (m = 0; m < 4; m += 2) { /* the fan's centre: the middle of the leaf's diagonal */
                int cv = S->centre_of[4 * (v - S->nverts) + m], e;
                for (e = S->mix_start[cv]; e < S->mix_start[cv + 1]; e++)
                    if (ash__self_push_mix(S, s, &nmix, S->mix_k[e], 0.5 * S->mix_w[e])) return ASH_ERR_NOMEM;
            }
        }
        S->mix_start[v + 1] = nmix;
        x0[0] = x0[1] = x0[2] = 0;
        for (q = S->mix_start[v]; q < nmix; q++)
            for (m = 0; m < 3; m++) x0[m] += S->mix_w[q] * S->mx0[3 * S->mix_k[q] + m];
    }
    S->nv = nv;
    return ASH_OK;
}

/* Which triangle tests each vertex and each edge: the first that has it, so a pair of
   primitives is tested once, from the pair of their owners. */
static ash_result ash__self_owners(ash_sheet *s)
{
    ash__self *S = s->self;
    size_t cap = 16, mask, t;
    int k;
    while (cap < 4 * (size_t)S->nt) cap *= 2;
    if (ASH__SELF_RESERVE(S, own, S->nt, 0) || ASH__SELF_RESERVE(S, vown, S->nv, 0) || ASH__SELF_RESERVE(S, ekey, cap, 0))
        return ASH_ERR_NOMEM;
    mask = cap - 1;
    memset(S->ekey, 0, sizeof(uint64_t) * cap);
    for (k = 0; k < S->nv; k++) S->vown[k] = -1;
    for (t = 0; t < (size_t)S->nt; t++) {
        const uint32_t *tr = S->tri + 3 * t;
        S->own[t] = 0;
        for (k = 0; k < 3; k++) {
            uint32_t a = tr[k], b = tr[(k + 1) % 3], lo = a < b ? a : b, hi = a < b ? b : a;
            uint64_t key = ((uint64_t)lo + 1) << 32 | hi;
            size_t h = (size_t)((key * 0x9E3779B97F4A7C15ull) >> 20) & mask;
            if (S->vown[a] < 0) { S->vown[a] = (int32_t)t; S->own[t] |= (uint8_t)(1u << k); }
            while (S->ekey[h] && S->ekey[h] != key) h = (h + 1) & mask;
            if (!S->ekey[h]) { S->ekey[h] = key; S->own[t] |= (uint8_t)(8u << k); }
        }
    }
    return ASH_OK;
}

/* Vertex v's position (with vel: and velocity) from its masses in buffer b. */
static void ash__self_vertex(const ash_sheet *s, const ash__buf *b, int v, double x[3], double *vel)
{
    const ash__self *S = s->self;
    int q;
    x[0] = x[1] = x[2] = 0;
    if (vel) vel[0] = vel[1] = vel[2] = 0;
    for (q = S->mix_start[v]; q < S->mix_start[v + 1]; q++) {
        size_t i = (size_t)s->g.active[S->mix_k[q]];
        double w = S->mix_w[q];
        x[0] += w * b->x[i]; x[1] += w * b->y[i]; x[2] += w * b->z[i];
        if (vel) { vel[0] += w * b->vx[i]; vel[1] += w * b->vy[i]; vel[2] += w * b->vz[i]; }
    }
}

/* The vertices' current positions into v1: at the start of each sweep, and for a pair's own
   vertices after it moved them (a sweep that moved nothing saw only fresh positions). */
static ash_result ash__self_refresh(ash_sheet *s, const ash__buf *b)
{
    ash__self *S = s->self;
    int v;
    if (ASH__SELF_RESERVE(S, v1, 3 * (size_t)S->nv, 0)) return ASH_ERR_NOMEM;
    for (v = 0; v < S->nv; v++) ash__self_vertex(s, b, v, S->v1 + 3 * (size_t)v, NULL);
    return ASH_OK;
}

/* --- broad phase: a hashed grid of the triangles' path bounds --- */

static uint64_t ash__self_cell_key(const int c[3])
{
    return (uint64_t)(uint32_t)c[0] | (uint64_t)(uint32_t)c[1] << 21 | (uint64_t)(uint32_t)c[2] << 42;
}

static size_t ash__self_bucket(const ash__self *S, uint64_t key)
{
    return (size_t)((key * 0x9E3779B97F4A7C15ull) >> 24) % (size_t)S->nbuckets;
}

/* Bounds of every triangle's paths from x0 to the current x1, grown by the thickness, binned
   in every cell they meet (a cell about the mean bound's size, at most 2^21 across). */
static ash_result ash__self_broad(ash_sheet *s, const ash__buf *b)
{
    ash_result r = ash__self_refresh(s, b);
    ash__self *S = s->self;
    double sum = 0, lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    size_t ne = 0, e;
    int t, k, m, q;
    if (r != ASH_OK) return r;
    if (ASH__SELF_RESERVE(S, box, 6 * (size_t)S->nt, 0) || ASH__SELF_RESERVE(S, clo, 3 * (size_t)S->nt, 0) ||
        ASH__SELF_RESERVE(S, chi, 3 * (size_t)S->nt, 0))
        return ASH_ERR_NOMEM;
    for (t = 0; t < S->nt; t++) {
        double *bx = S->box + 6 * (size_t)t;
        for (m = 0; m < 3; m++) { bx[m] = 1e300; bx[3 + m] = -1e300; }
        for (k = 0; k < 3; k++) {
            int v = (int)S->tri[3 * t + k];
            double x[3];
            const double *x0 = S->v0 + 3 * (size_t)v;
            for (m = 0; m < 3; m++) x[m] = S->v1[3 * (size_t)v + m];
            for (m = 0; m < 3; m++) {
                double a = x0[m] < x[m] ? x0[m] : x[m], c = x0[m] < x[m] ? x[m] : x0[m];
                if (a < bx[m]) bx[m] = a;
                if (c > bx[3 + m]) bx[3 + m] = c;
            }
        }
        if (!(bx[0] <= bx[3] && bx[1] <= bx[4] && bx[2] <= bx[5])) return ASH_ERR_NOT_FINITE; /* a NaN vertex */
        for (m = 0; m < 3; m++) {
            bx[m] -= 0.5 * ASH__SELF_REACH * S->th; bx[3 + m] += 0.5 * ASH__SELF_REACH * S->th;
            sum += bx[3 + m] - bx[m];
            if (bx[m] < lo[m]) lo[m] = bx[m];
            if (bx[3 + m] > hi[m]) hi[m] = bx[3 + m];
        }
    }
    if (!ash__finite(sum)) return ASH_ERR_NOT_FINITE;
    S->cell = S->nt ? sum / (3.0 * S->nt) : 1.0;
    for (m = 0; m < 3; m++) {
        if ((hi[m] - lo[m]) / S->cell > 1048576.0) S->cell = (hi[m] - lo[m]) / 1048576.0;
        S->lo[m] = lo[m];
    }
    if (!(S->cell > 0)) S->cell = 1.0;
    for (;;) { /* a few large triangles among small ones: the cell grows until the bins fit */
        double total = 0;
        for (t = 0; t < S->nt; t++) {
            const double *bx = S->box + 6 * (size_t)t;
            double n = 1;
            for (m = 0; m < 3; m++) {
                S->clo[3 * t + m] = (int)floor((bx[m] - S->lo[m]) / S->cell);
                S->chi[3 * t + m] = (int)floor((bx[3 + m] - S->lo[m]) / S->cell);
                n *= S->chi[3 * t + m] - S->clo[3 * t + m] + 1;
            }
            total += n;
        }
        if (total <= 16.0 * S->nt + 1024) { ne = (size_t)total; break; }
        S->cell *= 2;
    }
    S->nbuckets = 16;
    while ((size_t)S->nbuckets < ne && S->nbuckets < (1 << 28)) S->nbuckets *= 2;
    if (ASH__SELF_RESERVE(S, tcell, ne, 0) || ASH__SELF_RESERVE(S, ttri, ne, 0) || ASH__SELF_RESERVE(S, ecell, ne, 0) ||
        ASH__SELF_RESERVE(S, etri, ne, 0) || ASH__SELF_RESERVE(S, bstart, (size_t)S->nbuckets + 1, 0))
        return ASH_ERR_NOMEM;
    memset(S->bstart, 0, sizeof(int32_t) * ((size_t)S->nbuckets + 1));
    e = 0;
    for (t = 0; t < S->nt; t++) {
        int c[3];
        const int32_t *a = S->clo + 3 * t, *z = S->chi + 3 * t;
        for (c[2] = a[2]; c[2] <= z[2]; c[2]++)
            for (c[1] = a[1]; c[1] <= z[1]; c[1]++)
                for (c[0] = a[0]; c[0] <= z[0]; c[0]++) {
                    S->tcell[e] = ash__self_cell_key(c);
                    S->ttri[e++] = t;
                    S->bstart[ash__self_bucket(S, S->tcell[e - 1]) + 1]++;
                }
    }
    for (q = 0; q < S->nbuckets; q++) S->bstart[q + 1] += S->bstart[q];
    for (e = 0; e < ne; e++) {
        size_t h = ash__self_bucket(S, S->tcell[e]);
        S->ecell[S->bstart[h]] = S->tcell[e];
        S->etri[S->bstart[h]++] = S->ttri[e];
    }
    for (q = S->nbuckets; q > 0; q--) S->bstart[q] = S->bstart[q - 1];
    S->bstart[0] = 0;
    return ASH_OK;
}

/* --- the pairs of primitives --- */

/* A pair's relative position as sum a[k] vertex[v[k]]: a vertex and a triangle (1, -w0, -w1,
   -w2) or two edges ((1 - sa), sa, -(1 - tb), -tb). */
typedef struct ash__self_pair { int v[4]; double a[4]; } ash__self_pair;

enum { ASH__SELF_PROX, ASH__SELF_CCD, ASH__SELF_DETECT };

/* The impulse of a pair: the relative position changes by dx and the relative velocity by dv,
   each mass taking its weight over its mass of it. */
static void ash__self_apply(ash_sheet *s, ash__buf *b, const ash__self_pair *p, const double dx[3], const double dv[3])
{
    ash__self *S = s->self;
    int32_t k[128] = {0};
    double beta[128] = {0}, W = 0, scale = 1;
    int n = 0, c, q;
    for (c = 0; c < 4; c++)
        for (q = S->mix_start[p->v[c]]; q < S->mix_start[p->v[c] + 1]; q++) {
            int r = ash__merge_weight(k, beta, n, 128, (size_t)S->mix_k[q], p->a[c] * S->mix_w[q]);
            if (r >= 0) n = r;
        }
    for (q = 0; q < n; q++) W += beta[q] * beta[q] * S->minv[k[q]];
    if (!(W > 0)) return;
    /* a vertex made mostly of pinned masses would throw its few free ones by 1 / weight: the
       impulse shrinks (all of it, so momentum is still kept) until no mass moves more than
       ASH__SELF_LEVER times the pair; the next sweep, or a zone, does the rest */
    for (q = 0; q < n; q++) {
        double f = fabs(beta[q]) * S->minv[k[q]] / W;
        if (f * scale > ASH__SELF_LEVER) scale = ASH__SELF_LEVER / f;
    }
    for (q = 0; q < n; q++) {
        double f = scale * beta[q] * S->minv[k[q]] / W;
        size_t i = (size_t)s->g.active[k[q]];
        if (f == 0) continue;
        S->moved[k[q]] = S->sweep;
        ash__pending_fold(b, i);
        b->x[i] += f * dx[0]; b->y[i] += f * dx[1]; b->z[i] += f * dx[2];
        b->vx[i] += f * dv[0]; b->vy[i] += f * dv[1]; b->vz[i] += f * dv[2];
    }
    for (c = 0; c < 4; c++) ash__self_vertex(s, b, p->v[c], S->v1 + 3 * (size_t)p->v[c], NULL);
}

/* Relative position (and velocity) of a pair in buffer b, or at the start (b NULL). */
static void ash__self_relative(const ash_sheet *s, const ash__buf *b, const ash__self_pair *p, double r[3], double *vr)
{
    int c, m;
    r[0] = r[1] = r[2] = 0;
    if (vr) vr[0] = vr[1] = vr[2] = 0;
    for (c = 0; c < 4; c++) {
        double x[3], v[3];
        if (b) ash__self_vertex(s, b, p->v[c], x, vr ? v : NULL);
        else for (m = 0; m < 3; m++) x[m] = s->self->v0[3 * (size_t)p->v[c] + m];
        for (m = 0; m < 3; m++) {
            r[m] += p->a[c] * x[m];
            if (vr) vr[m] += p->a[c] * v[m];
        }
    }
}

/* Marks the masses of a pair as near another layer (coarsening keeps them). */
static void ash__self_mark(ash_sheet *s, const ash__self_pair *p)
{
    const ash__self *S = s->self;
    int c, q;
    for (c = 0; c < 4; c++)
        for (q = S->mix_start[p->v[c]]; q < S->mix_start[p->v[c] + 1]; q++)
            s->g.flags[s->g.active[S->mix_k[q]]] |= ASH__FLAG_LAYERED;
}

/* Distance in metres along the flat sheet between point p and segment a-b (material coordinates). */
static double ash__self_uv_seg(const ash_sheet *s, const float *p, const float *a, const float *b)
{
    double px = (p[0] - a[0]) * s->desc.size_x, py = (p[1] - a[1]) * s->desc.size_y;
    double ex = (b[0] - a[0]) * s->desc.size_x, ey = (b[1] - a[1]) * s->desc.size_y, l2 = ex * ex + ey * ey, t = 0;
    if (l2 > 0) { t = (px * ex + py * ey) / l2; t = t < 0 ? 0 : t > 1 ? 1 : t; }
    px -= t * ex; py -= t * ey;
    return sqrt(px * px + py * py);
}

/* Are these primitives neighbours along the sheet (nearer than 2 thicknesses)? v[0..np) one
   side, v[np..4) the other: the least distance from a vertex of one to an edge of the other. */
static int ash__self_neighbours(const ash_sheet *s, const int v[4], int np)
{
    const float *uv = s->self->fuv;
    double lim = 2 * s->self->th, d = HUGE_VAL;
    int a, b;
    for (a = 0; a < 4; a++) {
        int lo = a < np ? np : 0, hi = a < np ? 4 : np, n = hi - lo;
        for (b = 0; b < n; b++) {
            double e = ash__self_uv_seg(s, uv + 2 * v[a], uv + 2 * v[lo + b], uv + 2 * v[lo + (b + 1) % n]);
            if (e < d) d = e;
        }
    }
    return d < lim;
}

/* Closest point of triangle (a, b, c) to p: barycentric weights w (Ericson's regions). */
static void ash__self_closest_tri(const double p[3], const double a[3], const double b[3], const double c[3], double w[3])
{
    double ab[3], ac[3], ap[3], bp[3], cp[3], d1, d2, d3, d4, d5, d6, va, vb, vc, den;
    int k;
    for (k = 0; k < 3; k++) { ab[k] = b[k] - a[k]; ac[k] = c[k] - a[k]; ap[k] = p[k] - a[k]; }
    d1 = ash__dot(ab, ap); d2 = ash__dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) { w[0] = 1; w[1] = w[2] = 0; return; }
    for (k = 0; k < 3; k++) bp[k] = p[k] - b[k];
    d3 = ash__dot(ab, bp); d4 = ash__dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) { w[1] = 1; w[0] = w[2] = 0; return; }
    vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) { double v = d1 / (d1 - d3); w[0] = 1 - v; w[1] = v; w[2] = 0; return; }
    for (k = 0; k < 3; k++) cp[k] = p[k] - c[k];
    d5 = ash__dot(ab, cp); d6 = ash__dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) { w[2] = 1; w[0] = w[1] = 0; return; }
    vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) { double v = d2 / (d2 - d6); w[0] = 1 - v; w[2] = v; w[1] = 0; return; }
    va = d3 * d6 - d5 * d4;
    if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
        double v = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        w[1] = 1 - v; w[2] = v; w[0] = 0;
        return;
    }
    den = va + vb + vc;
    if (!(den > 0)) { w[0] = 1; w[1] = w[2] = 0; return; }
    w[1] = vb / den; w[2] = vc / den; w[0] = 1 - w[1] - w[2];
}

/* The pair's closest points in positions X (4 points, X[0..np) one side): its weights into p,
   the squared distance returned. */
static double ash__self_closest(double X[4][3], int np, ash__self_pair *p)
{
    double r[3];
    int k, m;
    if (np == 1) {
        double w[3];
        ash__self_closest_tri(X[0], X[1], X[2], X[3], w);
        p->a[0] = 1; p->a[1] = -w[0]; p->a[2] = -w[1]; p->a[3] = -w[2];
    } else {
        double sa, tb;
        ash__segment_closest(X[0], X[1], X[2], X[3], &sa, &tb);
        p->a[0] = 1 - sa; p->a[1] = sa; p->a[2] = -(1 - tb); p->a[3] = -tb;
    }
    for (m = 0; m < 3; m++) {
        r[m] = 0;
        for (k = 0; k < 4; k++) r[m] += p->a[k] * X[k][m];
    }
    return ash__dot(r, r);
}

/* The unit normal of a pair in positions X: the triangle's, or the two edges' cross product;
   0 if degenerate. */
static int ash__self_normal(double X[4][3], int np, double n[3])
{
    double e1[3], e2[3], len;
    int m;
    for (m = 0; m < 3; m++) {
        e1[m] = np == 1 ? X[2][m] - X[1][m] : X[1][m] - X[0][m];
        e2[m] = np == 1 ? X[3][m] - X[1][m] : X[3][m] - X[2][m];
    }
    ash__cross(e1, e2, n);
    len = ash__norm(n);
    if (!(len > 1e-300)) return 0;
    for (m = 0; m < 3; m++) n[m] /= len;
    return 1;
}

/* Proximity of one pair at the end of the interval (step 1). */
static int ash__self_proximity(ash_sheet *s, ash__buf *b, ash__self_pair *p, int np)
{
    ash__self *S = s->self;
    double X[4][3], X0[4][3], r[3], r0[3], vr[3], n[3], d2, gap, dx[3], dv[3], vn, jn, vt[3], lt, th = S->th;
    int k, m;
    for (k = 0; k < 4; k++)
        for (m = 0; m < 3; m++) { X[k][m] = S->v1[3 * (size_t)p->v[k] + m]; X0[k][m] = S->v0[3 * (size_t)p->v[k] + m]; }
    for (m = 0; m < 3; m++) { /* the two sides' bounds, ASH__SELF_REACH thicknesses apart at most */
        double alo = X[0][m], ahi = X[0][m], blo = X[np][m], bhi = X[np][m];
        for (k = 1; k < np; k++) { if (X[k][m] < alo) alo = X[k][m]; if (X[k][m] > ahi) ahi = X[k][m]; }
        for (k = np + 1; k < 4; k++) { if (X[k][m] < blo) blo = X[k][m]; if (X[k][m] > bhi) bhi = X[k][m]; }
        if (alo > bhi + ASH__SELF_REACH * th || blo > ahi + ASH__SELF_REACH * th) return 0;
    }
    /* the cache may be stale where an earlier pair of this sweep moved a shared mass */
    for (k = 0; k < 4; k++) ash__self_vertex(s, b, p->v[k], X[k], NULL);
    d2 = ash__self_closest(X, np, p);
    if (!(d2 < ASH__SELF_REACH * ASH__SELF_REACH * th * th)) return 0;
    /* only a vertex over a triangle's inside, or two edges nearest at inner points: the
       others are some other pair's inside case, and their slanted directions would rub the
       layers against each other with no friction to ask for it */
    if (np == 1 ? !(p->a[1] < 0 && p->a[2] < 0 && p->a[3] < 0) : !(p->a[0] > 0 && p->a[1] > 0 && p->a[2] < 0 && p->a[3] < 0))
        return 0;
    if (ash__self_neighbours(s, p->v, np)) return 0;
    ash__self_mark(s, p);
    ash__self_relative(s, b, p, r, vr);
    ash__self_relative(s, NULL, p, r0, NULL);
    /* the side the pair was on at the start: along the start's normal, or the separation
       itself when that is degenerate or edge-on */
    if (ash__self_normal(X0, np, n) && fabs(ash__dot(r0, n)) > 1e-3 * ash__norm(r0)) {
        double sg = ash__dot(r0, n) < 0 ? -1.0 : 1.0, len = sqrt(d2);
        for (m = 0; m < 3; m++) n[m] *= sg;
        len = ash__norm(r);
        if (len > 1e-9 * th && ash__dot(r, n) > 0)
            for (m = 0; m < 3; m++) n[m] = r[m] / len; /* still on its side: apart along the gap */
    } else {
        double len = ash__norm(r0);
        if (!(len > 0)) return 0;
        for (m = 0; m < 3; m++) n[m] = r0[m] / len;
    }
    gap = ash__dot(r, n);
    vn = ash__dot(vr, n);
    /* nearer than the thickness: out to it, and no approach; nearer than it will be by the
       next pass at this speed: only as fast as reaches it then (a layer resting on another
       under gravity stays in contact, so its friction acts at every pass) */
    jn = (gap < th ? 0.0 : (th - gap) / S->dt) - vn;
    if (!(gap < th) && !(jn > 0)) return 0;
    if (jn < 0) jn = 0;
    for (m = 0; m < 3; m++) dx[m] = (gap < th ? th - gap : 0.0) * n[m];
    for (m = 0; m < 3; m++) { dv[m] = jn * n[m]; vt[m] = vr[m] - vn * n[m]; }
    lt = ash__norm(vt);
    if (lt > 0) {
        /* Coulomb: the push out counts in the normal impulse as the speed it stands for */
        double jt = s->desc.self_friction * (jn + (gap < th ? (th - gap) / S->dt : 0.0)), f = jt >= lt ? 1.0 : jt / lt;
        for (m = 0; m < 3; m++) dv[m] -= f * vt[m];
    }
    ash__self_apply(s, b, p, dx, dv);
    s->stats.self_contacts++;
    return 1;
}

static double ash__self_cubic(const double c[4], double t) { return ((c[3] * t + c[2]) * t + c[1]) * t + c[0]; }

/* The cubic of coplanarity det[X1 - X0, X2 - X0, X3 - X0] of four points moving from X0s to
   X1s: coefficients of t^0 .. t^3. */
static void ash__self_coplanar(double A[4][3], double B[4][3], double c[4])
{
    double a0[3], b0[3], c0[3], ad[3], bd[3], cd[3], x00[3], x0d[3], xd0[3], xdd[3];
    int m;
    for (m = 0; m < 3; m++) {
        a0[m] = A[1][m] - A[0][m]; b0[m] = A[2][m] - A[0][m]; c0[m] = A[3][m] - A[0][m];
        ad[m] = (B[1][m] - B[0][m]) - a0[m]; bd[m] = (B[2][m] - B[0][m]) - b0[m]; cd[m] = (B[3][m] - B[0][m]) - c0[m];
    }
    ash__cross(a0, b0, x00); ash__cross(a0, bd, x0d); ash__cross(ad, b0, xd0); ash__cross(ad, bd, xdd);
    for (m = 0; m < 3; m++) x0d[m] += xd0[m];
    c[0] = ash__dot(x00, c0);
    c[1] = ash__dot(x00, cd) + ash__dot(x0d, c0);
    c[2] = ash__dot(x0d, cd) + ash__dot(xdd, c0);
    c[3] = ash__dot(xdd, cd);
}

/* The earliest time in [0, 1] at which the pair (positions X0 at the start, X1 at the end)
   is coplanar and within delta; -1 if none. Roots are bracketed between the cubic's
   turning points and bisected. */
static double ash__self_meet(double X0[4][3], double X1[4][3], int np, double delta, ash__self_pair *p)
{
    double c[4], t[4], disc, qa, qb, qc;
    int nt = 0, k, it, m, side;
    ash__self_coplanar(X0, X1, c); /* any order of the four points: only the sign changes */
    t[nt++] = 0;
    qa = 3 * c[3]; qb = 2 * c[2]; qc = c[1];
    if (fabs(qa) > 0) {
        disc = qb * qb - 4 * qa * qc;
        if (disc >= 0) {
            /* the stable pair of roots: a nearly quadratic cubic (qa tiny) must not lose the
               turning point between two roots to cancellation */
            double q = -0.5 * (qb + (qb < 0 ? -sqrt(disc) : sqrt(disc))), r1 = q / qa, r2 = q != 0 ? qc / q : r1;
            if (r1 > r2) { double x = r1; r1 = r2; r2 = x; }
            if (r1 > 0 && r1 < 1) t[nt++] = r1;
            if (r2 > 0 && r2 < 1 && r2 != r1) t[nt++] = r2;
        }
    } else if (fabs(qb) > 0) {
        double r1 = -qc / qb;
        if (r1 > 0 && r1 < 1) t[nt++] = r1;
    }
    t[nt++] = 1;
    for (k = 0; k + 1 < nt; k++) {
        double lo = t[k], hi = t[k + 1], flo = ash__self_cubic(c, lo), fhi = ash__self_cubic(c, hi), tm;
        double X[4][3];
        if (flo * fhi > 0) continue;
        /* the root of a monotone piece: regula falsi with the Illinois halving, to 1e-10 */
        for (it = 0, side = 0; it < 60 && flo != 0 && fhi != 0 && hi - lo > 1e-10; it++) {
            double mid = (lo * fhi - hi * flo) / (fhi - flo), fm;
            if (!(mid > lo && mid < hi)) mid = 0.5 * (lo + hi);
            fm = ash__self_cubic(c, mid);
            if (fm == 0) { lo = hi = mid; flo = 0; break; }
            if ((fm < 0) == (flo < 0)) { lo = mid; flo = fm; if (side == -1) fhi *= 0.5; side = -1; }
            else { hi = mid; fhi = fm; if (side == 1) flo *= 0.5; side = 1; }
        }
        tm = flo == 0 ? lo : fhi == 0 ? hi : 0.5 * (lo + hi);
        for (it = 0; it < 4; it++)
            for (m = 0; m < 3; m++) X[it][m] = X0[it][m] + tm * (X1[it][m] - X0[it][m]);
        if (ash__self_closest(X, np, p) < delta * delta) return tm;
    }
    return -1;
}

static int ash__self_find(ash__self *S, int k)
{
    while (S->zone[k] != k) { S->zone[k] = S->zone[S->zone[k]]; k = S->zone[k]; }
    return k;
}

/* Puts the masses of a pair into one impact zone. */
static void ash__self_merge(ash_sheet *s, const ash__self_pair *p)
{
    ash__self *S = s->self;
    int c, q, root = -1;
    for (c = 0; c < 4; c++)
        for (q = S->mix_start[p->v[c]]; q < S->mix_start[p->v[c] + 1]; q++) {
            int k = S->mix_k[q], r;
            if (S->zone[k] < 0) S->zone[k] = k;
            r = ash__self_find(S, k);
            if (root < 0) root = r;
            else if (r != root) S->zone[r] = root;
        }
}

/* Are all the masses of a pair in one impact zone already (then it moves as one piece)? */
static int ash__self_one_zone(ash__self *S, const ash__self_pair *p)
{
    int c, q, root = -1;
    for (c = 0; c < 4; c++)
        for (q = S->mix_start[p->v[c]]; q < S->mix_start[p->v[c] + 1]; q++) {
            int k = S->mix_k[q], r;
            if (S->zone[k] < 0) return 0;
            r = ash__self_find(S, k);
            if (root >= 0 && r != root) return 0;
            root = r;
        }
    return 1;
}

/* A pair along its paths (steps 2 and 3): returns 1 if it meets. CCD answers it, DETECT
   merges its masses into a zone. */
static int ash__self_continuous(ash_sheet *s, ash__buf *b, ash__self_pair *p, int np, int mode)
{
    ash__self *S = s->self;
    double X0[4][3], X1[4][3], Xt[4][3], lo[3], hi[3], t, n[3], r0[3], r1[3], dx[3], dv[3], dn, delta;
    int k, m;
    for (m = 0; m < 3; m++) { lo[m] = 1e300; hi[m] = -1e300; }
    for (k = 0; k < 4; k++)
        for (m = 0; m < 3; m++) { X1[k][m] = S->v1[3 * (size_t)p->v[k] + m]; X0[k][m] = S->v0[3 * (size_t)p->v[k] + m]; }
    /* bounds of the two sides' paths must meet */
    for (k = 0; k < np; k++)
        for (m = 0; m < 3; m++) {
            double a = X0[k][m] < X1[k][m] ? X0[k][m] : X1[k][m], c = X0[k][m] < X1[k][m] ? X1[k][m] : X0[k][m];
            if (a < lo[m]) lo[m] = a;
            if (c > hi[m]) hi[m] = c;
        }
    delta = 0.05 * S->th;
    for (m = 0; m < 3; m++) {
        double a = 1e300, c = -1e300;
        for (k = np; k < 4; k++) {
            double u = X0[k][m] < X1[k][m] ? X0[k][m] : X1[k][m], w = X0[k][m] < X1[k][m] ? X1[k][m] : X0[k][m];
            if (u < a) a = u;
            if (w > c) c = w;
        }
        if (a > hi[m] + delta || c < lo[m] - delta) return 0;
    }
    for (k = 0; k < 4; k++) ash__self_vertex(s, b, p->v[k], X1[k], NULL); /* fresh: see ash__self_proximity */
    {
        /* a pair's distance changes by at most twice its largest vertex displacement: one that
           starts farther apart than that cannot meet */
        double mv = 0, d0;
        for (k = 0; k < 4; k++) {
            double e[3], l2;
            for (m = 0; m < 3; m++) e[m] = X1[k][m] - X0[k][m];
            l2 = ash__dot(e, e);
            if (l2 > mv) mv = l2;
        }
        d0 = sqrt(ash__self_closest(X0, np, p));
        if (d0 > 2 * sqrt(mv) + delta) return 0;
    }
    if (mode == ASH__SELF_DETECT && ash__self_one_zone(S, p)) return 0;
    t = ash__self_meet(X0, X1, np, delta, p);
    if (t < 0) return 0;
    if (mode == ASH__SELF_DETECT) { ash__self_merge(s, p); return 1; }
    /* CCD: a pair that meets while separating has nothing to answer */
    for (k = 0; k < 4; k++)
        for (m = 0; m < 3; m++) Xt[k][m] = X0[k][m] + t * (X1[k][m] - X0[k][m]);
    ash__self_relative(s, NULL, p, r0, NULL);
    ash__self_relative(s, b, p, r1, NULL);
    if (!ash__self_normal(Xt, np, n)) {
        double len = ash__norm(r0);
        if (!(len > 0)) return 0;
        for (m = 0; m < 3; m++) n[m] = r0[m] / len;
    }
    if (ash__dot(r0, n) < 0 || (ash__dot(r0, n) == 0 && ash__dot(r1, n) > 0))
        for (m = 0; m < 3; m++) n[m] = -n[m];
    dn = ash__dot(r1, n) - ash__dot(r0, n); /* the relative normal displacement */
    if (dn >= 0) { /* they meet, yet part along n (n turns as they move): a zone's to settle */
        S->unanswered++;
        return 0;
    }
    for (m = 0; m < 3; m++) { dx[m] = -dn * n[m]; dv[m] = dx[m] / S->dt; }
    ash__self_apply(s, b, p, dx, dv);
    s->stats.self_impacts++;
    return 1;
}

static int ash__self_has(const uint32_t *tr, uint32_t v) { return tr[0] == v || tr[1] == v || tr[2] == v; }

/* The primitive pairs of triangles A and B that A and B own and that share no vertex. */
static int ash__self_tri_pair(ash_sheet *s, ash__buf *b, int A, int B, int mode)
{
    const ash__self *S = s->self;
    const uint32_t *ta = S->tri + 3 * (size_t)A, *tb = S->tri + 3 * (size_t)B;
    int k, e, hits = 0, side;
    ash__self_pair p;
    for (side = 0; side < 2; side++) {
        const uint32_t *tv = side ? tb : ta, *tt = side ? ta : tb;
        int T = side ? B : A;
        for (k = 0; k < 3; k++) {
            if (!(S->own[T] & (1u << k)) || ash__self_has(tt, tv[k])) continue;
            p.v[0] = (int)tv[k]; p.v[1] = (int)tt[0]; p.v[2] = (int)tt[1]; p.v[3] = (int)tt[2];
            hits += mode == ASH__SELF_PROX ? ash__self_proximity(s, b, &p, 1) : ash__self_continuous(s, b, &p, 1, mode);
        }
    }
    for (k = 0; k < 3; k++) {
        if (!(S->own[A] & (8u << k))) continue;
        for (e = 0; e < 3; e++) {
            uint32_t a0 = ta[k], a1 = ta[(k + 1) % 3], b0 = tb[e], b1 = tb[(e + 1) % 3];
            if (!(S->own[B] & (8u << e)) || a0 == b0 || a0 == b1 || a1 == b0 || a1 == b1) continue;
            p.v[0] = (int)a0; p.v[1] = (int)a1; p.v[2] = (int)b0; p.v[3] = (int)b1;
            hits += mode == ASH__SELF_PROX ? ash__self_proximity(s, b, &p, 2) : ash__self_continuous(s, b, &p, 2, mode);
        }
    }
    return hits;
}

/* Every pair of triangles whose bounds meet, once (in the first cell both are binned in):
   their primitive pairs in the given mode. Returns the number of pairs that responded. */
static ash_result ash__self_sweep(ash_sheet *s, ash__buf *b, int mode, int incremental, int *hits_out)
{
    ash__self *S = s->self;
    int q, t, hits = 0;
    if (incremental) {
        /* only pairs with a mass the last sweep moved can have changed: the others it found
           apart, and they still are */
        if (ASH__SELF_RESERVE(S, live, S->nt, 0)) return ASH_ERR_NOMEM;
        for (t = 0; t < S->nt; t++) {
            int c, e;
            S->live[t] = 0;
            for (c = 0; c < 3 && !S->live[t]; c++) {
                int v = (int)S->tri[3 * t + c];
                for (e = S->mix_start[v]; e < S->mix_start[v + 1]; e++)
                    if (S->moved[S->mix_k[e]] == S->sweep) { S->live[t] = 1; break; }
            }
        }
    }
    S->sweep++;
    for (q = 0; q < S->nbuckets; q++) {
        int e, f;
        for (e = S->bstart[q]; e < S->bstart[q + 1]; e++)
            for (f = e + 1; f < S->bstart[q + 1]; f++) {
                int A = S->etri[e], B = S->etri[f], m, c[3];
                const double *ba = S->box + 6 * (size_t)A, *bb = S->box + 6 * (size_t)B;
                if (S->ecell[e] != S->ecell[f] || A == B || (incremental && !S->live[A] && !S->live[B])) continue;
                for (m = 0; m < 3; m++) {
                    int la = S->clo[3 * A + m], lb = S->clo[3 * B + m];
                    c[m] = la > lb ? la : lb;
                    if (ba[m] > bb[3 + m] || bb[m] > ba[3 + m]) break;
                }
                if (m < 3 || ash__self_cell_key(c) != S->ecell[e]) continue;
                hits += ash__self_tri_pair(s, b, A, B, mode);
            }
    }
    *hits_out = hits;
    return ASH_OK;
}

/* Step 3: each zone moves by its masses' mass-weighted mean displacement (the pinned
   masses' mean, if it holds any) and takes their mean velocity. zsum per root: mass, pins,
   mass x displacement, mass x velocity (pins: displacement only). */
static void ash__self_move_zones(ash_sheet *s, ash__buf *b)
{
    ash__self *S = s->self;
    int k, m;
    for (k = 0; k < S->nm; k++)
        if (S->zone[k] >= 0) memset(S->zsum + 8 * (size_t)ash__self_find(S, k), 0, 8 * sizeof(double));
    for (k = 0; k < S->nm; k++) {
        size_t i = (size_t)s->g.active[k];
        double *z, d[3], mass;
        if (S->zone[k] < 0) continue;
        z = S->zsum + 8 * (size_t)ash__self_find(S, k);
        ash__pending_fold(b, i);
        d[0] = b->x[i] - S->mx0[3 * k]; d[1] = b->y[i] - S->mx0[3 * k + 1]; d[2] = b->z[i] - S->mx0[3 * k + 2];
        if (S->minv[k] == 0) {
            if (z[1] == 0) z[2] = z[3] = z[4] = 0; /* the first pin replaces the free masses' sums */
            z[1] += 1;
            for (m = 0; m < 3; m++) z[2 + m] += d[m];
            continue;
        }
        mass = 1.0 / S->minv[k];
        z[0] += mass;
        if (z[1] == 0) for (m = 0; m < 3; m++) z[2 + m] += mass * d[m];
        z[5] += mass * b->vx[i]; z[6] += mass * b->vy[i]; z[7] += mass * b->vz[i];
    }
    for (k = 0; k < S->nm; k++) {
        size_t i = (size_t)s->g.active[k];
        const double *z;
        double D[3], V[3];
        if (S->zone[k] < 0 || S->minv[k] == 0) continue;
        z = S->zsum + 8 * (size_t)ash__self_find(S, k);
        for (m = 0; m < 3; m++) {
            D[m] = z[2 + m] / (z[1] > 0 ? z[1] : z[0]);
            V[m] = z[1] > 0 ? D[m] / S->dt : z[5 + m] / z[0];
        }
        b->x[i] = S->mx0[3 * k] + D[0]; b->y[i] = S->mx0[3 * k + 1] + D[1]; b->z[i] = S->mx0[3 * k + 2] + D[2];
        b->vx[i] = V[0]; b->vy[i] = V[1]; b->vz[i] = V[2];
        S->moved[k] = S->sweep;
        if (ash__self_find(S, k) == k) s->stats.self_zones++;
    }
}

/* The last resort, when the zones did not separate in ASH__SELF_ZONES rounds: every free mass
   back where it started, at rest. */
static void ash__self_freeze(ash_sheet *s, ash__buf *b)
{
    ash__self *S = s->self;
    int k;
    for (k = 0; k < S->nm; k++) {
        size_t i = (size_t)s->g.active[k];
        if (S->minv[k] == 0) continue;
        ash__pending_clear(b, i);
        b->x[i] = S->mx0[3 * k]; b->y[i] = S->mx0[3 * k + 1]; b->z[i] = S->mx0[3 * k + 2];
        b->vx[i] = b->vy[i] = b->vz[i] = 0;
    }
}

enum { ASH__SELF_SWEEPS = 3, ASH__SELF_ZONES = 40 };

/* One interval's self-collision on the state in buf[s->cur] (dt: the interval's length). */
static ash_result ash__self_pass(ash_sheet *s, double dt)
{
    ash__buf *b = &s->g.buf[s->cur];
    ash__self *S = s->self;
    ash_result r;
    int it, hits;
    double c0 = ash__now(s);
    S->dt = dt;
    S->th = s->desc.thickness;
    if ((r = ash__self_masses(s)) != ASH_OK || (r = ash__self_surface(s)) != ASH_OK || (r = ash__self_owners(s)) != ASH_OK ||
        (r = ash__self_broad(s, b)) != ASH_OK)
        goto done;
    if ((r = ash__self_sweep(s, b, ASH__SELF_PROX, 0, &hits)) != ASH_OK) goto done;
    S->unanswered = 0;
    for (it = 0; it < ASH__SELF_SWEEPS; it++) {
        if ((r = ash__self_broad(s, b)) != ASH_OK || (r = ash__self_sweep(s, b, ASH__SELF_CCD, it > 0, &hits)) != ASH_OK) goto done;
        if (!hits) break;
    }
    if (!hits && !S->unanswered) goto done;
    for (it = 0; it < ASH__SELF_ZONES; it++) { /* the first sweep sees every pair: an unanswered one moved nothing */
        if ((r = ash__self_broad(s, b)) != ASH_OK || (r = ash__self_sweep(s, b, ASH__SELF_DETECT, it > 0, &hits)) != ASH_OK) goto done;
        if (!hits) goto done;
        ash__self_move_zones(s, b);
    }
    ash__self_freeze(s, b);
    s->stats.self_freezes++;
done:
    s->stats.step.self_collision += ash__now(s) - c0;
    s->stats.step.collision += ash__now(s) - c0;
    if (r == ASH_ERR_NOT_FINITE) r = ASH_OK; /* a diverged state: ash__all_finite rolls it back */
    return r;
}

#endif /* ASH__IMPLEMENTED */
#endif /* ADAPTIVE_SHEET_IMPLEMENTATION */

/*
   MIT License

   Copyright (c) 2026 the adaptive_sheet authors

   Permission is hereby granted, free of charge, to any person obtaining a copy of this software
   and associated documentation files (the "Software"), to deal in the Software without
   restriction, including without limitation the rights to use, copy, modify, merge, publish,
   distribute, sublicense, and/or sell copies of the Software, and to permit persons to whom the
   Software is furnished to do so, subject to the following conditions:

   The above copyright notice and this permission notice shall be included in all copies or
   substantial portions of the Software.

   THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR IMPLIED, INCLUDING
   BUT NOT LIMITED TO THE WARRANTIES OF MERCHANTABILITY, FITNESS FOR A PARTICULAR PURPOSE AND
   NONINFRINGEMENT. IN NO EVENT SHALL THE AUTHORS OR COPYRIGHT HOLDERS BE LIABLE FOR ANY CLAIM,
   DAMAGES OR OTHER LIABILITY, WHETHER IN AN ACTION OF CONTRACT, TORT OR OTHERWISE, ARISING FROM,
   OUT OF OR IN CONNECTION WITH THE SOFTWARE OR THE USE OR OTHER DEALINGS IN THE SOFTWARE.
*/
