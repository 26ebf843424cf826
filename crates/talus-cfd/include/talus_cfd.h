/* talus_cfd.h: the C interface of Talus's coupled CFD-DEM run.
 * Generated from crates/talus-cfd/src/ffi.rs by its `header` test; do not edit.
 * Licence: MIT OR Apache-2.0. */
#ifndef TALUS_CFD_H
#define TALUS_CFD_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* A coupled run (opaque). */
typedef struct TalusCfd TalusCfd;

/* The interface version: a solver built against another one must refuse to run. */
#define TALUS_CFD_ABI_VERSION 1

/* Success. */
#define TALUS_CFD_OK 0

/* A null pointer, a negative count or a buffer of the wrong size. */
#define TALUS_CFD_BAD_ARGUMENT 1

/* The call could not be done (bad mesh, unstable DEM, ...): see talus_cfd_last_error. */
#define TALUS_CFD_ERROR 2

/* Talus panicked (a bug): see talus_cfd_last_error; the handle should be destroyed. */
#define TALUS_CFD_PANIC 3

/* The interface version this library implements (TALUS_CFD_ABI_VERSION). */
uint32_t talus_cfd_abi_version(void);

/* Copies the calling thread's last error message into buf (at most cap − 1 bytes and a
   NUL); returns the message's full length in bytes. */
size_t talus_cfd_last_error(char *buf, size_t cap);

/* A coupled run of the Talus scene at scene_path (UTF-8, NUL-terminated); null on failure,
   with the reason in talus_cfd_last_error. */
TalusCfd *talus_cfd_create(const char *scene_path);

/* Frees a handle (null is ignored). */
void talus_cfd_destroy(TalusCfd *h);

/* Gives the run the solver's mesh (OpenFOAM's lists): n_points points (xyz), n_faces
   faces as face_offsets (n_faces + 1) into face_points, owner per face, neighbour
   per internal face (the first n_internal faces). */
int32_t talus_cfd_set_mesh(TalusCfd *h, int32_t n_points, const double *points, int32_t n_faces, const int32_t *face_offsets, const int32_t *face_points, const int32_t *owner, int32_t n_internal, const int32_t *neighbour);

/* Computes the overlap list {cell, body, λ, solid centroid} of the bodies where they are now. */
int32_t talus_cfd_begin_step(TalusCfd *h);

/* The length of the overlap list (−1 for a null handle). */
int64_t talus_cfd_overlap_count(const TalusCfd *h);

/* Copies the overlap list into the caller's arrays of n entries (n must be the list's
   length): cell, body, λ, solid volume and solid centroid (xyz) of each. */
int32_t talus_cfd_overlap_view(const TalusCfd *h, int64_t n, int32_t *cells, int32_t *bodies, double *lambda, double *volume, double *centroids);

/* Fills lambda (n_cells values) with the bodies' solid fraction of every cell. */
int32_t talus_cfd_fill_lambda(const TalusCfd *h, int32_t n_cells, double *lambda);

/* For each of n_points points (points, xyz each), the index of the body whose true surface
   contains it, or −1, into body (the sharp forcing's solid cells). */
int32_t talus_cfd_inside(const TalusCfd *h, int32_t n_points, const double *points, int32_t *body);

/* For each of n_rays rays (origins and unit dirs, xyz each), the distance at which it
   first enters a body's true surface, within max_t, into t, and that body's index into
   body; max_t and −1 where it enters none (0 for a ray starting inside a body). */
int32_t talus_cfd_ray_entry(const TalusCfd *h, int32_t n_rays, const double *origins, const double *dirs, double max_t, double *t, int32_t *body);

/* Per body, this rank's Σ λ f V and Σ (x_s − x_b) × λ f V for a force density f (3 per
   cell): out gets 6 values per body (force xyz, torque xyz). */
int32_t talus_cfd_partial_loads(const TalusCfd *h, int32_t n_cells, const double *f, int32_t n_bodies, double *out);

/* Fills u_body (3 n_cells values) with the bodies' λ-weighted rigid velocity in every
   cell, Σ λ (v + ω × (x_s − x_b)); zero where no body is. */
int32_t talus_cfd_body_velocity(const TalusCfd *h, int32_t n_cells, double *u_body);

/* The direct-forcing update: in every cell a body covers, f += α λ (U_b − U) / dt with U_b
   the body's rigid velocity at the solid centroid (u and f: 3 n_cells values each). */
int32_t talus_cfd_update_forcing(const TalusCfd *h, int32_t n_cells, const double *u, double *f, double alpha, double dt);

/* Sets the fluid's force and torque on every body (6 values per body), held over the coming
   talus_cfd_advance calls until set again. */
int32_t talus_cfd_set_loads(TalusCfd *h, int32_t n_bodies, const double *loads);

/* talus_cfd_set_trial under-relaxed: the new target is u + ω (G − u) with u the previous
   target and G what talus_cfd_set_trial would set; ω = omega0 (in (0, 1]) at a step's first
   call, then Aitken's factor from the body's last two residuals (docs/interface.md). The same
   fixed point, reached where the plain iteration would diverge. */
int32_t talus_cfd_set_trial_relaxed(TalusCfd *h, int32_t n_bodies, const double *loads, double dt, double omega0, double *change);

/* Sets every body's forcing target (used by talus_cfd_body_velocity and
   talus_cfd_update_forcing until the next talus_cfd_advance) to the velocity and spin it
   would reach over dt under the fluid's load loads (6 values per body, as for
   talus_cfd_set_loads) and the DEM's last contact and gravity forces: the body equation
   iterated over the outer correctors of a step. change (may be null) gets the largest change
   of a target from the previous one [m/s]. */
int32_t talus_cfd_set_trial(TalusCfd *h, int32_t n_bodies, const double *loads, double dt, double *change);

/* Makes talus_cfd_begin_step project the bodies inflated by delta ≥ 0 [m]: spheres as of
   radius r + δ, mesh bodies scaled so that their nearest face moves out by δ (0, the default:
   the bodies as they are). For a forcing that blends a covered cell's velocity by λ, whose
   no-slip surface lies about 0.2 cells inside the body's (docs/cfd-coupling.md). */
int32_t talus_cfd_set_forcing_offset(TalusCfd *h, double delta);

/* Opens the DEM's output in the directory dir (UTF-8, NUL-terminated) as talus run
   writes it: summary.json, scene.toml, stats.csv and vtk/ (particles, mesh bodies'
   surfaces) at each talus_cfd_snapshot, final.csv at talus_cfd_finish. A Talus run
   directory there is cleared first; any other non-empty directory is refused. */
int32_t talus_cfd_open_output(TalusCfd *h, const char *dir);

/* Writes a snapshot of the bodies (a stats.csv row, the VTK files). */
int32_t talus_cfd_snapshot(TalusCfd *h);

/* Ends the output: final.csv and summary.json. */
int32_t talus_cfd_finish(TalusCfd *h);

/* Copies the scene's gravity (xyz, m/s²) into g: the acceleration the DEM applies to the
   bodies, and the one a solver's buoyancy −ρ_f V g uses. */
int32_t talus_cfd_gravity(const TalusCfd *h, double *g);

/* Copies every body's forcing target, velocity and spin (xyz each), into the caller's arrays
   of 3 n_bodies values: the trial ones after talus_cfd_set_trial, else the bodies' own. */
int32_t talus_cfd_trial_states(const TalusCfd *h, int32_t n_bodies, double *vel, double *omega);

/* Advances the DEM over a flow step dt (a whole multiple of the scene's DEM step), the loads
   frozen. */
int32_t talus_cfd_advance(TalusCfd *h, double dt);

/* The number of bodies (−1 for a null handle). */
int32_t talus_cfd_body_count(const TalusCfd *h);

/* Copies every body's id, centre of mass, velocity and angular velocity (xyz each) into the
   caller's arrays of n_bodies entries. */
int32_t talus_cfd_body_states(const TalusCfd *h, int32_t n_bodies, int64_t *ids, double *pos, double *vel, double *omega);

/* Copies every body's volume (exact for its mesh: Σ λ V over the cells of a mesh that holds
   it) and mass into the caller's arrays of n_bodies entries. */
int32_t talus_cfd_body_volumes(const TalusCfd *h, int32_t n_bodies, double *volume, double *mass);

/* A hash of the step and every body's state bits, for comparing replicated runs (0 for a null
   handle). */
uint64_t talus_cfd_checksum(const TalusCfd *h);

#ifdef __cplusplus
}
#endif

#endif /* TALUS_CFD_H */
