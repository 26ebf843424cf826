//! The C functions (`include/talus_cfd.h`, generated from this file by the `header` test):
//! doubles and 32-bit labels as OpenFOAM's, vectors as packed xyz triplets; the caller's
//! buffers are borrowed for the call; every function returns a status (`TALUS_CFD_OK`, or an
//! error whose message `talus_cfd_last_error` copies out) and catches panics. The only
//! allocation that outlives a call is the handle, which `talus_cfd_destroy` frees.
#![allow(unsafe_code)]

use crate::coupling::Coupling;
use std::cell::RefCell;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The interface version: a solver built against another one must refuse to run.
pub const TALUS_CFD_ABI_VERSION: u32 = 1;
/// Success.
pub const TALUS_CFD_OK: i32 = 0;
/// A null pointer, a negative count or a buffer of the wrong size.
pub const TALUS_CFD_BAD_ARGUMENT: i32 = 1;
/// The call could not be done (bad mesh, unstable DEM, ...): see `talus_cfd_last_error`.
pub const TALUS_CFD_ERROR: i32 = 2;
/// Talus panicked (a bug): see `talus_cfd_last_error`; the handle should be destroyed.
pub const TALUS_CFD_PANIC: i32 = 3;

/// A coupled run (opaque to C).
pub struct TalusCfd {
    run: Coupling,
}

thread_local! {
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

fn set_error(msg: String) {
    LAST_ERROR.with(|e| *e.borrow_mut() = msg);
}

/// Runs `f`, turning its error into a status and a message, and a panic into `TALUS_CFD_PANIC`.
fn guard(f: impl FnOnce() -> Result<(), (i32, String)>) -> i32 {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => TALUS_CFD_OK,
        Ok(Err((code, msg))) => {
            set_error(msg);
            code
        }
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            set_error(format!("Talus panicked (a bug, please report it): {msg}"));
            TALUS_CFD_PANIC
        }
    }
}

fn bad(msg: impl Into<String>) -> (i32, String) {
    (TALUS_CFD_BAD_ARGUMENT, msg.into())
}

/// A path argument: a NUL-terminated UTF-8 string.
///
/// # Safety
/// `p` must be null or a NUL-terminated string.
unsafe fn path_arg(p: *const c_char, what: &str) -> Result<std::path::PathBuf, (i32, String)> {
    if p.is_null() {
        return Err(bad(format!("the {what} is null")));
    }
    // SAFETY: non-null and NUL-terminated, as the caller promises
    let s = unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|_| bad(format!("the {what} is not UTF-8")))?;
    Ok(std::path::PathBuf::from(s))
}

fn failed(msg: String) -> (i32, String) {
    (TALUS_CFD_ERROR, msg)
}

fn count(n: i32, what: &str) -> Result<usize, (i32, String)> {
    usize::try_from(n).map_err(|_| bad(format!("{what} = {n} is negative")))
}

/// `n_bodies` checked against the run's number of bodies.
fn bodies(h: &TalusCfd, n_bodies: i32) -> Result<usize, (i32, String)> {
    let n = count(n_bodies, "n_bodies")?;
    if n != h.run.body_count() {
        return Err(bad(format!("n_bodies = {n}, the run has {}", h.run.body_count())));
    }
    Ok(n)
}

/// The caller's `n` values at `p` (null allowed only for n = 0).
///
/// # Safety
/// `p` must point to `n` readable values that stay valid and unchanged for the call.
unsafe fn input<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], (i32, String)> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(bad(format!("{what} is null")));
    }
    // SAFETY: non-null, and the caller promises n readable values for the call
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// The caller's buffer of `n` values at `p` (null allowed only for n = 0).
///
/// # Safety
/// `p` must point to `n` writable values that nothing else touches during the call.
unsafe fn output<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], (i32, String)> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(bad(format!("{what} is null")));
    }
    // SAFETY: non-null, and the caller promises n writable values for the call
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// # Safety
/// `h` must be null or a handle from `talus_cfd_create` not yet destroyed.
unsafe fn handle<'a>(h: *const TalusCfd) -> Result<&'a TalusCfd, (i32, String)> {
    // SAFETY: the caller passes a live handle or null
    unsafe { h.as_ref() }.ok_or_else(|| bad("the handle is null"))
}

/// # Safety
/// As [`handle`], and no other call may use the handle at the same time.
unsafe fn handle_mut<'a>(h: *mut TalusCfd) -> Result<&'a mut TalusCfd, (i32, String)> {
    // SAFETY: the caller passes a live handle or null, used by this call alone
    unsafe { h.as_mut() }.ok_or_else(|| bad("the handle is null"))
}

/// The interface version this library implements (`TALUS_CFD_ABI_VERSION`).
#[no_mangle]
pub extern "C" fn talus_cfd_abi_version() -> u32 {
    TALUS_CFD_ABI_VERSION
}

/// Copies the calling thread's last error message into `buf` (at most `cap` − 1 bytes and a
/// NUL); returns the message's full length in bytes.
///
/// # Safety
/// `buf` must be null or point to `cap` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_last_error(buf: *mut c_char, cap: usize) -> usize {
    LAST_ERROR.with(|e| {
        let msg = e.borrow();
        if !buf.is_null() && cap > 0 {
            let n = msg.len().min(cap - 1);
            // SAFETY: buf holds cap ≥ n + 1 bytes
            unsafe {
                std::ptr::copy_nonoverlapping(msg.as_ptr().cast::<c_char>(), buf, n);
                *buf.add(n) = 0;
            }
        }
        msg.len()
    })
}

/// A coupled run of the Talus scene at `scene_path` (UTF-8, NUL-terminated); null on failure,
/// with the reason in `talus_cfd_last_error`.
///
/// # Safety
/// `scene_path` must be null or a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_create(scene_path: *const c_char) -> *mut TalusCfd {
    let mut out = std::ptr::null_mut();
    let status = guard(|| {
        // SAFETY: null or NUL-terminated, as the caller promises
        let path = unsafe { path_arg(scene_path, "scene path") }?;
        let run = Coupling::from_scene(&path, &[]).map_err(failed)?;
        out = Box::into_raw(Box::new(TalusCfd { run }));
        Ok(())
    });
    if status != TALUS_CFD_OK {
        return std::ptr::null_mut();
    }
    out
}

/// Frees a handle (null is ignored).
///
/// # Safety
/// `h` must be null or a handle from `talus_cfd_create`, not used again.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_destroy(h: *mut TalusCfd) {
    if !h.is_null() {
        // SAFETY: made by Box::into_raw in talus_cfd_create, destroyed once
        drop(unsafe { Box::from_raw(h) });
    }
}

/// Gives the run the solver's mesh (OpenFOAM's lists): `n_points` points (xyz), `n_faces`
/// faces as `face_offsets` (n_faces + 1) into `face_points`, `owner` per face, `neighbour`
/// per internal face (the first `n_internal` faces).
///
/// # Safety
/// Every pointer must hold the number of values its counts give.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn talus_cfd_set_mesh(
    h: *mut TalusCfd,
    n_points: i32,
    points: *const f64,
    n_faces: i32,
    face_offsets: *const i32,
    face_points: *const i32,
    owner: *const i32,
    n_internal: i32,
    neighbour: *const i32,
) -> i32 {
    guard(|| {
        // SAFETY: the caller's pointers and counts, checked for null
        unsafe {
            let h = handle_mut(h)?;
            let (np, nf, ni) = (
                count(n_points, "n_points")?,
                count(n_faces, "n_faces")?,
                count(n_internal, "n_internal")?,
            );
            let offsets = input(face_offsets, nf + 1, "face_offsets")?;
            let total = count(*offsets.last().unwrap_or(&0), "the last face offset")?;
            h.run
                .set_mesh(
                    input(points, 3 * np, "points")?,
                    offsets,
                    input(face_points, total, "face_points")?,
                    input(owner, nf, "owner")?,
                    input(neighbour, ni, "neighbour")?,
                )
                .map_err(failed)
        }
    })
}

/// Computes the overlap list {cell, body, λ, solid centroid} of the bodies where they are now.
///
/// # Safety
/// `h` must be a live handle.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_begin_step(h: *mut TalusCfd) -> i32 {
    // SAFETY: the caller's handle
    guard(|| unsafe { handle_mut(h) }?.run.begin_step().map_err(failed))
}

/// The length of the overlap list (−1 for a null handle).
///
/// # Safety
/// `h` must be null or a live handle.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_overlap_count(h: *const TalusCfd) -> i64 {
    // SAFETY: the caller's handle
    match unsafe { h.as_ref() } {
        Some(h) => h.run.overlaps().len() as i64,
        None => -1,
    }
}

/// Copies the overlap list into the caller's arrays of `n` entries (`n` must be the list's
/// length): cell, body, λ, solid volume and solid centroid (xyz) of each.
///
/// # Safety
/// Each array must hold `n` entries (`centroids` 3 n).
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_overlap_view(
    h: *const TalusCfd,
    n: i64,
    cells: *mut i32,
    bodies: *mut i32,
    lambda: *mut f64,
    volume: *mut f64,
    centroids: *mut f64,
) -> i32 {
    guard(|| {
        // SAFETY: the caller's handle and buffers, checked for null
        unsafe {
            let h = handle(h)?;
            let list = h.run.overlaps();
            let n = usize::try_from(n).map_err(|_| bad(format!("n = {n} is negative")))?;
            if n != list.len() {
                return Err(bad(format!("n = {n}, the list holds {}", list.len())));
            }
            let (c, b, l, v, x) = (
                output(cells, n, "cells")?,
                output(bodies, n, "bodies")?,
                output(lambda, n, "lambda")?,
                output(volume, n, "volume")?,
                output(centroids, 3 * n, "centroids")?,
            );
            for (k, o) in list.iter().enumerate() {
                c[k] = o.cell as i32;
                b[k] = o.body as i32;
                l[k] = o.lambda;
                v[k] = o.volume;
                x[3 * k..3 * k + 3].copy_from_slice(&o.centroid.to_array());
            }
            Ok(())
        }
    })
}

/// Fills `lambda` (`n_cells` values) with the bodies' solid fraction of every cell.
///
/// # Safety
/// `lambda` must hold `n_cells` values.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_fill_lambda(h: *const TalusCfd, n_cells: i32, lambda: *mut f64) -> i32 {
    guard(|| {
        // SAFETY: the caller's handle and buffer
        unsafe {
            let h = handle(h)?;
            let out = output(lambda, count(n_cells, "n_cells")?, "lambda")?;
            h.run.fill_lambda(out).map_err(bad)
        }
    })
}

/// For each of `n_points` points (`points`, xyz each), the index of the body whose true surface
/// contains it, or −1, into `body` (the sharp forcing's solid cells).
///
/// # Safety
/// `points` must hold 3 `n_points` values, `body` `n_points`.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_inside(
    h: *const TalusCfd,
    n_points: i32,
    points: *const f64,
    body: *mut i32,
) -> i32 {
    guard(|| {
        // SAFETY: the caller's handle and buffers
        unsafe {
            let h = handle(h)?;
            let n = count(n_points, "n_points")?;
            let (x, out) = (input(points, 3 * n, "points")?, output(body, n, "body")?);
            h.run.inside(x, out).map_err(bad)
        }
    })
}

/// For each of `n_rays` rays (`origins` and unit `dirs`, xyz each), the distance at which it
/// first enters a body's true surface, within `max_t`, into `t`, and that body's index into
/// `body`; `max_t` and −1 where it enters none (0 for a ray starting inside a body).
///
/// # Safety
/// `origins` and `dirs` must hold 3 `n_rays` values, `t` and `body` `n_rays`.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_ray_entry(
    h: *const TalusCfd,
    n_rays: i32,
    origins: *const f64,
    dirs: *const f64,
    max_t: f64,
    t: *mut f64,
    body: *mut i32,
) -> i32 {
    guard(|| {
        // SAFETY: the caller's handle and buffers
        unsafe {
            let h = handle(h)?;
            let n = count(n_rays, "n_rays")?;
            let (o, d) = (input(origins, 3 * n, "origins")?, input(dirs, 3 * n, "dirs")?);
            let (t, b) = (output(t, n, "t")?, output(body, n, "body")?);
            h.run.ray_entry(o, d, max_t, t, b).map_err(bad)
        }
    })
}

/// Per body, this rank's Σ λ f V and Σ (x_s − x_b) × λ f V for a force density `f` (3 per
/// cell): `out` gets 6 values per body (force xyz, torque xyz).
///
/// # Safety
/// `f` must hold 3 `n_cells` values, `out` 6 `n_bodies`.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_partial_loads(
    h: *const TalusCfd,
    n_cells: i32,
    f: *const f64,
    n_bodies: i32,
    out: *mut f64,
) -> i32 {
    guard(|| {
        // SAFETY: the caller's handle and buffers
        unsafe {
            let h = handle(h)?;
            let f = input(f, 3 * count(n_cells, "n_cells")?, "f")?;
            let out = output(out, 6 * count(n_bodies, "n_bodies")?, "out")?;
            h.run.partial_loads(f, out).map_err(bad)
        }
    })
}

/// Fills `u_body` (3 `n_cells` values) with the bodies' λ-weighted rigid velocity in every
/// cell, Σ λ (v + ω × (x_s − x_b)); zero where no body is.
///
/// # Safety
/// `u_body` must hold 3 `n_cells` values.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_body_velocity(h: *const TalusCfd, n_cells: i32, u_body: *mut f64) -> i32 {
    guard(|| {
        // SAFETY: the caller's handle and buffer
        unsafe {
            let h = handle(h)?;
            let out = output(u_body, 3 * count(n_cells, "n_cells")?, "u_body")?;
            h.run.body_velocity(out).map_err(bad)
        }
    })
}

/// The direct-forcing update: in every cell a body covers, f += α λ (U_b − U) / dt with U_b
/// the body's rigid velocity at the solid centroid (`u` and `f`: 3 `n_cells` values each).
///
/// # Safety
/// `u` and `f` must hold 3 `n_cells` values each and not overlap.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_update_forcing(
    h: *const TalusCfd,
    n_cells: i32,
    u: *const f64,
    f: *mut f64,
    alpha: f64,
    dt: f64,
) -> i32 {
    guard(|| {
        // SAFETY: the caller's handle and buffers
        unsafe {
            let h = handle(h)?;
            let n = 3 * count(n_cells, "n_cells")?;
            let (u, f) = (input(u, n, "u")?, output(f, n, "f")?);
            h.run.update_forcing(u, f, alpha, dt).map_err(bad)
        }
    })
}

/// Sets the fluid's force and torque on every body (6 values per body), held over the coming
/// `talus_cfd_advance` calls until set again.
///
/// # Safety
/// `loads` must hold 6 `n_bodies` values.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_set_loads(h: *mut TalusCfd, n_bodies: i32, loads: *const f64) -> i32 {
    guard(|| {
        // SAFETY: the caller's handle and buffer
        unsafe {
            let h = handle_mut(h)?;
            let loads = input(loads, 6 * count(n_bodies, "n_bodies")?, "loads")?;
            h.run.set_loads(loads).map_err(bad)
        }
    })
}

/// `talus_cfd_set_trial` under-relaxed: the new target is u + ω (G − u) with u the previous
/// target and G what `talus_cfd_set_trial` would set; ω = `omega0` (in (0, 1]) at a step's first
/// call, then Aitken's factor from the body's last two residuals (docs/interface.md). The same
/// fixed point, reached where the plain iteration would diverge.
///
/// # Safety
/// `loads` must hold 6 `n_bodies` values; `change` must be null or point to a double.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_set_trial_relaxed(
    h: *mut TalusCfd,
    n_bodies: i32,
    loads: *const f64,
    dt: f64,
    omega0: f64,
    change: *mut f64,
) -> i32 {
    guard(|| {
        // SAFETY: the caller's handle and buffers
        unsafe {
            let h = handle_mut(h)?;
            let loads = input(loads, 6 * count(n_bodies, "n_bodies")?, "loads")?;
            let c = h.run.set_trial_relaxed(loads, dt, omega0).map_err(bad)?;
            if !change.is_null() {
                *change = c;
            }
            Ok(())
        }
    })
}

/// Sets every body's forcing target (used by `talus_cfd_body_velocity` and
/// `talus_cfd_update_forcing` until the next `talus_cfd_advance`) to the velocity and spin it
/// would reach over `dt` under the fluid's load `loads` (6 values per body, as for
/// `talus_cfd_set_loads`) and the DEM's last contact and gravity forces: the body equation
/// iterated over the outer correctors of a step. `change` (may be null) gets the largest change
/// of a target from the previous one [m/s].
///
/// # Safety
/// `loads` must hold 6 `n_bodies` values; `change` must be null or point to a double.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_set_trial(
    h: *mut TalusCfd,
    n_bodies: i32,
    loads: *const f64,
    dt: f64,
    change: *mut f64,
) -> i32 {
    guard(|| {
        // SAFETY: the caller's handle and buffers
        unsafe {
            let h = handle_mut(h)?;
            let loads = input(loads, 6 * count(n_bodies, "n_bodies")?, "loads")?;
            let c = h.run.set_trial(loads, dt).map_err(bad)?;
            if !change.is_null() {
                *change = c;
            }
            Ok(())
        }
    })
}

/// Makes `talus_cfd_begin_step` project the bodies inflated by `delta` ≥ 0 [m]: spheres as of
/// radius r + δ, mesh bodies scaled so that their nearest face moves out by δ (0, the default:
/// the bodies as they are). For a forcing that blends a covered cell's velocity by λ, whose
/// no-slip surface lies about 0.2 cells inside the body's (docs/cfd-coupling.md).
///
/// # Safety
/// `h` must be a live handle.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_set_forcing_offset(h: *mut TalusCfd, delta: f64) -> i32 {
    // SAFETY: the caller's handle
    guard(|| unsafe { handle_mut(h) }?.run.set_forcing_offset(delta).map_err(bad))
}

/// Opens the DEM's output in the directory `dir` (UTF-8, NUL-terminated) as `talus run`
/// writes it: `summary.json`, `scene.toml`, `stats.csv` and `vtk/` (particles, mesh bodies'
/// surfaces) at each `talus_cfd_snapshot`, `final.csv` at `talus_cfd_finish`. A Talus run
/// directory there is cleared first; any other non-empty directory is refused.
///
/// # Safety
/// `dir` must be a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_open_output(h: *mut TalusCfd, dir: *const c_char) -> i32 {
    guard(|| {
        // SAFETY: the caller's handle and string
        unsafe {
            let h = handle_mut(h)?;
            let dir = path_arg(dir, "dir")?;
            h.run.open_output(&dir).map_err(failed)
        }
    })
}

/// Writes a snapshot of the bodies (a `stats.csv` row, the VTK files).
///
/// # Safety
/// `h` must be a live handle.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_snapshot(h: *mut TalusCfd) -> i32 {
    // SAFETY: the caller's handle
    guard(|| unsafe { handle_mut(h) }?.run.snapshot().map_err(failed))
}

/// Ends the output: `final.csv` and `summary.json`.
///
/// # Safety
/// `h` must be a live handle.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_finish(h: *mut TalusCfd) -> i32 {
    // SAFETY: the caller's handle
    guard(|| unsafe { handle_mut(h) }?.run.finish_output().map_err(failed))
}

/// Copies the scene's gravity (xyz, m/s²) into `g`: the acceleration the DEM applies to the
/// bodies, and the one a solver's buoyancy −ρ_f V g uses.
///
/// # Safety
/// `g` must hold 3 values.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_gravity(h: *const TalusCfd, g: *mut f64) -> i32 {
    guard(|| {
        // SAFETY: the caller's handle and buffer
        unsafe {
            let h = handle(h)?;
            output(g, 3, "g")?.copy_from_slice(&h.run.sim().config().gravity.to_array());
            Ok(())
        }
    })
}

/// Copies every body's forcing target, velocity and spin (xyz each), into the caller's arrays
/// of 3 `n_bodies` values: the trial ones after `talus_cfd_set_trial`, else the bodies' own.
///
/// # Safety
/// `vel` and `omega` must hold 3 `n_bodies` values.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_trial_states(
    h: *const TalusCfd,
    n_bodies: i32,
    vel: *mut f64,
    omega: *mut f64,
) -> i32 {
    guard(|| {
        // SAFETY: the caller's handle and buffers
        unsafe {
            let h = handle(h)?;
            let n = bodies(h, n_bodies)?;
            let (v, w) = (output(vel, 3 * n, "vel")?, output(omega, 3 * n, "omega")?);
            for (b, s) in h.run.trial_states().iter().enumerate() {
                v[3 * b..3 * b + 3].copy_from_slice(&s[0].to_array());
                w[3 * b..3 * b + 3].copy_from_slice(&s[1].to_array());
            }
            Ok(())
        }
    })
}

/// Advances the DEM over a flow step `dt` (a whole multiple of the scene's DEM step), the loads
/// frozen.
///
/// # Safety
/// `h` must be a live handle.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_advance(h: *mut TalusCfd, dt: f64) -> i32 {
    // SAFETY: the caller's handle
    guard(|| unsafe { handle_mut(h) }?.run.advance(dt).map(|_| ()).map_err(failed))
}

/// The number of bodies (−1 for a null handle).
///
/// # Safety
/// `h` must be null or a live handle.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_body_count(h: *const TalusCfd) -> i32 {
    // SAFETY: the caller's handle
    match unsafe { h.as_ref() } {
        Some(h) => h.run.body_count() as i32,
        None => -1,
    }
}

/// Copies every body's id, centre of mass, velocity and angular velocity (xyz each) into the
/// caller's arrays of `n_bodies` entries.
///
/// # Safety
/// `ids` must hold `n_bodies` values, the others 3 `n_bodies`.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_body_states(
    h: *const TalusCfd,
    n_bodies: i32,
    ids: *mut i64,
    pos: *mut f64,
    vel: *mut f64,
    omega: *mut f64,
) -> i32 {
    guard(|| {
        // SAFETY: the caller's handle and buffers
        unsafe {
            let h = handle(h)?;
            let n = bodies(h, n_bodies)?;
            let (id, x, v, w) = (
                output(ids, n, "ids")?,
                output(pos, 3 * n, "pos")?,
                output(vel, 3 * n, "vel")?,
                output(omega, 3 * n, "omega")?,
            );
            for (b, s) in h.run.body_states().iter().enumerate() {
                id[b] = h.run.body_id(b).unwrap_or(0) as i64;
                x[3 * b..3 * b + 3].copy_from_slice(&s[0].to_array());
                v[3 * b..3 * b + 3].copy_from_slice(&s[1].to_array());
                w[3 * b..3 * b + 3].copy_from_slice(&s[2].to_array());
            }
            Ok(())
        }
    })
}

/// Copies every body's volume (exact for its mesh: Σ λ V over the cells of a mesh that holds
/// it) and mass into the caller's arrays of `n_bodies` entries.
///
/// # Safety
/// `volume` and `mass` must hold `n_bodies` values.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_body_volumes(
    h: *const TalusCfd,
    n_bodies: i32,
    volume: *mut f64,
    mass: *mut f64,
) -> i32 {
    guard(|| {
        // SAFETY: the caller's handle and buffers
        unsafe {
            let h = handle(h)?;
            let n = bodies(h, n_bodies)?;
            let (v, m) = (output(volume, n, "volume")?, output(mass, n, "mass")?);
            for (b, (vb, mb)) in h.run.body_volumes_and_masses().into_iter().enumerate() {
                v[b] = vb;
                m[b] = mb;
            }
            Ok(())
        }
    })
}

/// A hash of the step and every body's state bits, for comparing replicated runs (0 for a null
/// handle).
///
/// # Safety
/// `h` must be null or a live handle.
#[no_mangle]
pub unsafe extern "C" fn talus_cfd_checksum(h: *const TalusCfd) -> u64 {
    // SAFETY: the caller's handle
    unsafe { h.as_ref() }.map_or(0, |h| h.run.checksum())
}
