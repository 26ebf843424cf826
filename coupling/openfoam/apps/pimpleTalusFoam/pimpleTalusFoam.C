/*---------------------------------------------------------------------------*\
    pimpleTalusFoam: incompressible laminar flow (PIMPLE) with Talus bodies
    immersed in it through their exact solid fraction lambda, the bodies
    moved by Talus's DEM under the fluid's force and torque.

    Part of Talus's OpenFOAM coupling (coupling/openfoam). Licence:
    GPL-3.0-or-later, as OpenFOAM, which it links. Written for Talus against
    OpenFOAM's libraries; the method is described in docs/cfd-coupling.md.

    One time step:
      1. Talus gives lambda and the solid centroid of every (cell, body) pair
         at the bodies' pose (with the blend, the bodies inflated by
         forcingOffset cells, 0.2 by default); M0 = sum lambda U V per body (and
         its moment), the momentum of the fluid inside each body at the start.
         The sharp forcing (the default, sharpForcing.H) finds its solid and
         interface cells and their interpolation lines.
      2. Outer correctors: the momentum predictor with the forcing implicit:
         the sharp forcing's rows (the solid cells move with the body, the
         interface cells take the quadratic interpolation through the surface's
         velocity and the fluid beyond), or the blend,
         chi (u_b - U) with chi = A_s lambda/(1 - lambda), A_s the diagonal
         of the spatial operator and u_b the bodies' rigid velocity at their
         trial velocity (lambda-weighted where bodies share a cell), so that a
         covered cell's velocity becomes the blend lambda u_b + (1 - lambda) U~
         of the bodies' motion and of what its neighbours give it, however its
         neighbours are forced too; the forcing either took (for the sharp
         rows the residual of the cells' own equation, for the blend
         f = chi (u_b - U)) then enters the pressure correction explicitly,
         in the flux
         (rA f)_f . S_f and in U = HbyA - rA grad p + rA f, with the fluid's
         own diagonal (no contrast across the bodies' surfaces).
      3. The body equation of Kempe & Froehlich (2012) from the loads:
         F = rho_f (-sum f V + (M - M0)/dt) - rho_f V_b g, and the same form
         for the torque; the trial velocity of the next corrector follows
         from F, the DEM's last contact and gravity forces and the body's
         mass and inertia (talus_cfd_set_trial; under-relaxed with Aitken's
         factor for the sharp forcing, talus_cfd_set_trial_relaxed).
      4. The DEM advances over dt with F frozen (its own sub-steps and
         contacts); on several processors each holds the whole DEM, the
         loads are summed over processors and the replicated states are
         compared through Talus's checksum.

    Case: the usual p and U, constant/transportProperties with nu and rho,
    constant/talus.toml the Talus scene of the bodies (its gravity is the
    buoyancy's), system/fvSolution PIMPLE as for pimpleFoam (the momentum
    predictor always runs; forcing (sharp or blend), forcingOffset and
    forcingStrength (the blend's), ddtCorr and transposedStress optional:
    sharp, 0.2, 1, yes, yes; symmetryPatches, the
    patches that are mirror planes through every body's centre, optional:
    the bodies' loads are then their whole's). Writes lambda
    and f with the fields, postProcessing/talus/bodies.dat (one line per
    body and step: t id x y z vx vy vz wx wy wz Fx Fy Fz Tx Ty Tz), and the
    DEM's output in talus/ (stats.csv, vtk/ at the write times, final.csv).
\*---------------------------------------------------------------------------*/

#include "fvCFD.H"
#include "pimpleControl.H"
#include "fvOptions.H"
#include "OFstream.H"
#include "talusFoam.H"
#include "sharpForcing.H"

using talusFoam::check;
using talusFoam::giveMesh;

#include <chrono>
#include <cstdint>
#include <vector>

// Seconds spent in the coupling's parts: lambda, forcing, loads, DEM.
struct CouplingTimes
{
    double lambda = 0, forcing = 0, loads = 0, dem = 0;
};

static double since(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Sums a per-body list over the processors.
static void sumOverProcessors(std::vector<double>& v)
{
    List<scalar> l(label(v.size()));
    forAll(l, i)
    {
        l[i] = v[i];
    }
    reduce(l, sumOp<List<scalar>>());
    forAll(l, i)
    {
        v[i] = l[i];
    }
}

// The mirror planes through the bodies' centres (unit normals): the case is the part of a
// symmetric one on one side of each, and a body's integrals are its whole's.
static std::vector<vector> mirrorNormals;
static std::vector<point> mirrorPoints;
static std::vector<word> mirrorNames;

// Stops the run when a body's centre has left a mirror plane (by more than 1e-9 of its size):
// its initial velocity or its contacts were not symmetric, and the mirror images no longer
// describe the case.
static void checkOnMirrorPlanes
(
    const std::vector<int64_t>& ids, const std::vector<double>& x, const std::vector<double>& vol,
    const scalar t
)
{
    for (size_t k = 0; k < mirrorNormals.size(); ++k)
    {
        for (size_t b = 0; b < ids.size(); ++b)
        {
            const point xb(x[3*b], x[3*b + 1], x[3*b + 2]);
            if (mag((xb - mirrorPoints[k]) & mirrorNormals[k]) > 1e-9*Foam::cbrt(vol[b]))
            {
                FatalErrorInFunction << "symmetryPatches: at t = " << t << " body "
                    << label(ids[b]) << "'s centre " << xb << " is not on the plane of patch "
                    << mirrorNames[k] << " (a body off the plane would need its mirror image"
                    << " as another body: every body's centre must start on each mirror plane,"
                    << " with no velocity across it, and its contacts be symmetric about it)"
                    << exit(FatalError);
            }
        }
    }
}

// Adds the mirror images of a body's integrals (6 values: a vector's, then its moment's about
// the body's centre): a vector q and its images make (I + R) q with R = I - 2 n n, the moment
// (a pseudo-vector, whose image is -R M) (I - R) M.
static void addMirrorImages(double* v)
{
    for (const vector& n : mirrorNormals)
    {
        const scalar qn = n.x()*v[0] + n.y()*v[1] + n.z()*v[2];
        const scalar mn = n.x()*v[3] + n.y()*v[4] + n.z()*v[5];
        for (int k = 0; k < 3; ++k)
        {
            v[k] = 2*(v[k] - qn*n[k]);
            v[3 + k] = 2*mn*n[k];
        }
    }
}

// Per body, sum lambda_b q V and its moment for a cell field q, over all processors (and the
// mirror images).
static std::vector<double> bodyIntegrals(TalusCfd* h, const volVectorField& q, label nBodies)
{
    std::vector<double> out(6*nBodies, 0.0);
    check
    (
        talus_cfd_partial_loads
        (
            h, q.mesh().nCells(),
            reinterpret_cast<const double*>(q.primitiveField().cdata()),
            nBodies, out.data()
        ),
        "talus_cfd_partial_loads"
    );
    sumOverProcessors(out);
    for (label b = 0; b < nBodies; ++b)
    {
        addMirrorImages(&out[6*b]);
    }
    return out;
}

// The planes of the patches named in symmetryPatches: each must be flat, the planes mutually
// perpendicular, and every body's centre on each (its mirror image is then itself).
static void readMirrorPlanes
(
    const fvMesh& mesh, const dictionary& dict, TalusCfd* h, const std::vector<double>& volume
)
{
    const wordList names(dict.lookupOrDefault<wordList>("symmetryPatches", wordList()));
    const label nBodies = label(volume.size());
    std::vector<int64_t> ids(nBodies);
    std::vector<double> x(3*nBodies), v(3*nBodies), w(3*nBodies);
    check(talus_cfd_body_states(h, nBodies, ids.data(), x.data(), v.data(), w.data()), "talus_cfd_body_states");
    for (const word& name : names)
    {
        const label id = mesh.boundaryMesh().findPatchID(name);
        if (id < 0)
        {
            FatalErrorInFunction << "symmetryPatches: no patch " << name << exit(FatalError);
        }
        const fvPatch& patch = mesh.boundary()[id];
        if (patch.type() != "symmetryPlane" && patch.type() != "symmetry")
        {
            FatalErrorInFunction << "symmetryPatches: patch " << name << " is of type "
                << patch.type() << ", not symmetryPlane or symmetry (the flow must be mirrored"
                << " there too)" << exit(FatalError);
        }
        const vector area = gSum(patch.Sf());
        const scalar total = gSum(patch.magSf());
        if (total <= 0 || mag(area) < (1 - 1e-9)*total)
        {
            FatalErrorInFunction << "symmetryPatches: patch " << name << " is not flat"
                << exit(FatalError);
        }
        // the normal, its round-off components dropped (an axis-aligned plane's images then
        // cancel the crosswise loads exactly and the body stays on the plane)
        vector n = area/mag(area);
        for (direction k = 0; k < 3; ++k)
        {
            if (mag(n[k]) < 1e-12)
            {
                n[k] = 0;
            }
        }
        n /= mag(n);
        const point c = gSum(patch.Cf()*patch.magSf())/total;
        const scalar size = Foam::sqrt(total);
        if (gMax(mag((patch.Cf() - c) & n)()) > 1e-9*size)
        {
            FatalErrorInFunction << "symmetryPatches: patch " << name << " is not flat"
                << exit(FatalError);
        }
        for (const vector& m : mirrorNormals)
        {
            if (mag(m & n) > 1e-9)
            {
                FatalErrorInFunction << "symmetryPatches: patch " << name
                    << " is not perpendicular to the ones before it" << exit(FatalError);
            }
        }
        Info<< "pimpleTalusFoam: mirror plane " << name << " through " << c << ", normal " << n
            << endl;
        mirrorNormals.push_back(n);
        mirrorPoints.push_back(c);
        mirrorNames.push_back(name);
    }
    checkOnMirrorPlanes(ids, x, volume, mesh.time().value());
}

int main(int argc, char* argv[])
{
    argList::addNote
    (
        "Incompressible laminar flow with Talus bodies immersed through their solid fraction"
    );
    #include "setRootCaseLists.H"
    #include "createTime.H"
    #include "createMesh.H"

    pimpleControl pimple(mesh);

    IOdictionary transportProperties
    (
        IOobject
        (
            "transportProperties", runTime.constant(), mesh,
            IOobject::MUST_READ_IF_MODIFIED, IOobject::NO_WRITE
        )
    );
    const dimensionedScalar nu("nu", dimViscosity, transportProperties);
    const dimensionedScalar rhoF("rho", dimDensity, transportProperties);

    Info<< "Reading p and U" << endl;
    volScalarField p
    (
        IOobject("p", runTime.timeName(), mesh, IOobject::MUST_READ, IOobject::AUTO_WRITE),
        mesh
    );
    volVectorField U
    (
        IOobject("U", runTime.timeName(), mesh, IOobject::MUST_READ, IOobject::AUTO_WRITE),
        mesh
    );
    #include "createPhi.H"
    label pRefCell = 0;
    scalar pRefValue = 0.0;
    setRefCell(p, pimple.dict(), pRefCell, pRefValue);
    mesh.setFluxRequired(p.name());
    #include "createFvOptions.H"
    #include "initContinuityErrs.H"

    // the forcing (force per unit mass the bodies put on the fluid) and lambda
    volVectorField f
    (
        IOobject("f", runTime.timeName(), mesh, IOobject::NO_READ, IOobject::AUTO_WRITE),
        mesh,
        dimensionedVector(dimAcceleration, Zero)
    );
    volScalarField lambda
    (
        IOobject("lambda", runTime.timeName(), mesh, IOobject::NO_READ, IOobject::AUTO_WRITE),
        mesh,
        dimensionedScalar(dimless, Zero)
    );

    // the Talus run: constant/talus.toml of the (undecomposed) case
    if (talus_cfd_abi_version() != TALUS_CFD_ABI_VERSION)
    {
        FatalErrorInFunction << "libtalus_cfd implements another interface version"
            << exit(FatalError);
    }
    const fileName scene = runTime.globalPath()/"constant"/"talus.toml";
    TalusCfd* h = talus_cfd_create(scene.c_str());
    if (!h)
    {
        check(TALUS_CFD_ERROR, "talus_cfd_create");
    }
    giveMesh(h, mesh);
    const label nBodies = talus_cfd_body_count(h);
    std::vector<double> volume(nBodies), mass(nBodies);
    check(talus_cfd_body_volumes(h, nBodies, volume.data(), mass.data()), "talus_cfd_body_volumes");
    double g[3];
    check(talus_cfd_gravity(h, g), "talus_cfd_gravity");
    readMirrorPlanes(mesh, pimple.dict(), h, volume);
    // the forcing: "sharp" (the no-slip condition on the true surface: sharpForcing.H) or
    // "blend" (lambda-weighted, the bodies inflated by forcingOffset)
    const word forcing = pimple.dict().lookupOrDefault<word>("forcing", "sharp");
    const bool sharp = forcing == "sharp";
    if (!sharp && forcing != "blend")
    {
        FatalErrorInFunction << "forcing " << forcing << ": the forcing is blend or sharp"
            << exit(FatalError);
    }
    if (sharp && (pimple.dict().found("forcingOffset") || pimple.dict().found("forcingStrength")))
    {
        FatalErrorInFunction << "forcingOffset and forcingStrength belong to the blend forcing;"
            << " the sharp forcing puts the no-slip condition on the true surface"
            << exit(FatalError);
    }
    const scalar alpha = pimple.dict().lookupOrDefault<scalar>("forcingStrength", 1.0);
    const bool ddtCorr = pimple.dict().lookupOrDefault<bool>("ddtCorr", true);
    // the viscous stress's transposed-gradient part, div(nu dev2(grad(U)^T)), explicit as in
    // pimpleFoam; it vanishes for a divergence-free field of constant nu, and explicit it bounds
    // the time step to a diffusion number nu dt / h^2 of a few: "no" drops it (icoFoam's form)
    const bool transposedStress = pimple.dict().lookupOrDefault<bool>("transposedStress", true);
    // the bodies are projected inflated by this many cells (the size of the smallest cell):
    // the blend's no-slip surface lies about 0.2 cells inside the true one
    // (docs/cfd-coupling.md: calibrated on Zick & Homsy's array at 12 and 20 cells per
    // diameter, where it gives K to 0.1 %)
    const scalar offsetCells =
        sharp ? 0 : pimple.dict().lookupOrDefault<scalar>("forcingOffset", 0.2);
    const scalar hMin = Foam::cbrt(gMin(mesh.V().field()));
    check(talus_cfd_set_forcing_offset(h, offsetCells*hMin), "talus_cfd_set_forcing_offset");
    Info<< "pimpleTalusFoam: " << nBodies << " bodies from " << scene
        << ", rho = " << rhoF.value() << ", nu = " << nu.value()
        << ", forcing " << forcing;
    if (!sharp)
    {
        Info<< ", strength " << alpha << ", offset " << offsetCells << " cells ("
            << offsetCells*hMin << " m)";
    }
    Info<< endl;
    talusFoam::SharpForcing sharpForcing(mesh);
    std::vector<int64_t> stepIds(nBodies);
    std::vector<double> stepX(3*nBodies), stepV(3*nBodies), stepW(3*nBodies);
    // Per body, the sum of q V over the sharp forcing's replaced cells and its moment, over all
    // processors (and the mirror images)
    auto sharpRowSums = [&](const volVectorField& q)
    {
        std::vector<double> out = sharpForcing.partialSums(q, stepX, nBodies);
        sumOverProcessors(out);
        for (label b = 0; b < nBodies; ++b)
        {
            addMirrorImages(&out[6*b]);
        }
        return out;
    };

    autoPtr<OFstream> bodiesOut;
    if (Pstream::master())
    {
        const fileName dir = runTime.globalPath()/"postProcessing"/"talus";
        mkDir(dir);
        bodiesOut.reset(new OFstream(dir/"bodies.dat"));
        bodiesOut() << "# t id x y z vx vy vz wx wy wz Fx Fy Fz Tx Ty Tz" << nl;
        bodiesOut().precision(12);
    }
    // the DEM's own output (as talus run writes it) in the case's talus/, by the master
    if (Pstream::master())
    {
        const fileName dir = runTime.globalPath()/"talus";
        check(talus_cfd_open_output(h, dir.c_str()), "talus_cfd_open_output");
        check(talus_cfd_snapshot(h), "talus_cfd_snapshot");
    }
    std::vector<double> loads(6*nBodies, 0.0);
    CouplingTimes times;
    label steps = 0;
    const auto runStart = std::chrono::steady_clock::now();
    volVectorField uBody(IOobject("uBody", mesh), mesh, dimensionedVector(dimVelocity, Zero));
    volVectorField uTarget(IOobject("uTarget", mesh), mesh, dimensionedVector(dimVelocity, Zero));
    volScalarField chi(IOobject("chi", mesh), mesh, dimensionedScalar(inv(dimTime), Zero));
    // a cell inside a body follows it to this share (chi = A lambda / (1 - lambda) stays finite)
    const scalar lambdaMax = 1 - 1e-6;

    Info<< "\nStarting time loop\n" << endl;
    while (runTime.run())
    {
        #include "CourantNo.H"
        ++runTime;
        const scalar dt = runTime.deltaTValue();
        Info<< "Time = " << runTime.timeName() << nl << endl;

        // 1. lambda where the bodies are; the fluid's momentum inside them
        auto t0 = std::chrono::steady_clock::now();
        check(talus_cfd_begin_step(h), "talus_cfd_begin_step");
        check
        (
            talus_cfd_fill_lambda(h, mesh.nCells(), lambda.primitiveFieldRef().data()),
            "talus_cfd_fill_lambda"
        );
        lambda.correctBoundaryConditions();
        if (sharp)
        {
            check
            (
                talus_cfd_body_states
                (
                    h, nBodies, stepIds.data(), stepX.data(), stepV.data(), stepW.data()
                ),
                "talus_cfd_body_states"
            );
            sharpForcing.update(h, lambda);
        }
        const std::vector<double> m0 = bodyIntegrals(h, U, nBodies);
        times.lambda += since(t0);

        while (pimple.loop())
        {
            // the momentum equation of the fluid
            tmp<fvVectorMatrix> tUEqn
            (
                fvm::ddt(U) + fvm::div(phi, U) - fvm::laplacian(nu, U) == fvOptions(U)
            );
            if (transposedStress)
            {
                tUEqn.ref() -= fvc::div(nu*dev2(T(fvc::grad(U))));
            }
            fvVectorMatrix& UEqn = tUEqn.ref();
            // the diagonal of the fluid's spatial operator alone (convection, diffusion): the
            // equation's less its time derivative's, so that the blend does not depend on dt
            const scalarField aSpatial
            (
                sharp
              ? scalarField()
              : scalarField(UEqn.A()().primitiveField() - fvm::ddt(U)().A()().primitiveField())
            );
            UEqn.relax();

            // 2. the forcing, implicit in the predictor
            t0 = std::chrono::steady_clock::now();
            if (sharp)
            {
                // the rows of the solid and interface cells replaced, with the bodies'
                // target velocities; the force density they took is their own equation's
                // residual
                check
                (
                    talus_cfd_trial_states(h, nBodies, stepV.data(), stepW.data()),
                    "talus_cfd_trial_states"
                );
                fvOptions.constrain(UEqn);
                // grad p once, for the predictor and for the force density
                const volVectorField gradP(fvc::grad(p));
                fvVectorMatrix forced(UEqn == -gradP);
                // (and U near the bodies smoothed locally before the solver's sweeps)
                sharpForcing.apply(forced, U, stepX, stepV, stepW);
                times.forcing += since(t0);
                forced.solve();
                fvOptions.correct(U);
                sharpForcing.forceDensity(UEqn, U, gradP, f);
            }
            else
            {
                // the blend: chi (u_b - U) with chi = A_s lambda/(1 - lambda), A_s the diagonal
                // of the spatial operator, so that at steady state a covered cell's velocity is
                // the lambda-weighted blend lambda u_b + (1 - lambda) U~ of the bodies' motion
                // and of what its neighbours give it; a cell inside a body (lambda 1) moves with
                // it to 1e-6
                check
                (
                    talus_cfd_body_velocity
                    (
                        h, mesh.nCells(),
                        reinterpret_cast<double*>(uBody.primitiveFieldRef().data())
                    ),
                    "talus_cfd_body_velocity"
                );
                {
                    const scalarField& a = aSpatial;
                    scalarField& c = chi.primitiveFieldRef();
                    vectorField& ub = uTarget.primitiveFieldRef();
                    forAll(c, i)
                    {
                        const scalar l = lambda[i];
                        c[i] = l > 0 ? alpha*a[i]*l/(1 - min(l, lambdaMax)) : 0;
                        ub[i] = l > 0 ? uBody[i]/l : vector::zero;
                    }
                    chi.correctBoundaryConditions();
                    uTarget.correctBoundaryConditions();
                }
                fvOptions.constrain(UEqn);
                {
                    // the predictor with the forcing implicit, which gives each covered cell the
                    // blend however its neighbours are forced too; then the forcing it took,
                    // f = chi (u_b - U), explicit in the pressure correction (which keeps the
                    // fluid's own diagonal: no contrast across the bodies' surfaces)
                    fvVectorMatrix forced(UEqn + fvm::Sp(chi, U) - chi*uTarget);
                    times.forcing += since(t0);
                    solve(forced == -fvc::grad(p));
                    fvOptions.correct(U);
                    f = chi*(uTarget - U);
                    f.correctBoundaryConditions();
                }
            }

            // 1/A and the forcing's velocity rAU f and flux stay the same over the pressure
            // correctors (UEqn and f change only in the predictor): computed once
            const volScalarField rAU(1.0/UEqn.A());
            const volVectorField rAUf(rAU*f);
            const surfaceScalarField phiF(fvc::flux(rAUf));
            while (pimple.correct())
            {
                volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p));
                surfaceScalarField phiHbyA("phiHbyA", fvc::flux(HbyA) + phiF);
                if (ddtCorr)
                {
                    phiHbyA += fvc::interpolate(rAU)*fvc::ddtCorr(U, phi);
                }
                if (p.needReference())
                {
                    adjustPhi(phiHbyA, U, p);
                }
                constrainPressure(p, U, phiHbyA, rAU);
                while (pimple.correctNonOrthogonal())
                {
                    fvScalarMatrix pEqn(fvm::laplacian(rAU, p) == fvc::div(phiHbyA));
                    pEqn.setReference(pRefCell, pRefValue);
                    pEqn.solve(mesh.solver(p.select(pimple.finalInnerIter())));
                    if (pimple.finalNonOrthogonalIter())
                    {
                        phi = phiHbyA - pEqn.flux();
                    }
                }
                #include "continuityErrs.H"
                p.relax();
                U = HbyA - rAU*fvc::grad(p) + rAUf;
                U.correctBoundaryConditions();
                fvOptions.correct(U);
            }
            t0 = std::chrono::steady_clock::now();

            // 3. the loads (for the blend the forcing per unit solid volume is f / lambda)
            // and the trial velocity of the body equation
            std::vector<double> pf;
            if (sharp)
            {
                // the force density acts in the replaced cells, at their centres
                pf = sharpRowSums(f);
            }
            else
            {
                volVectorField fPerSolid
                (
                    IOobject("fPerSolid", mesh),
                    f/max(lambda, dimensionedScalar("small", dimless, SMALL))
                );
                pf = bodyIntegrals(h, fPerSolid, nBodies);
            }
            const std::vector<double> m = bodyIntegrals(h, U, nBodies);
            for (label i = 0; i < 6*nBodies; ++i)
            {
                loads[i] = rhoF.value()*(-pf[i] + (m[i] - m0[i])/dt);
            }
            for (label b = 0; b < nBodies; ++b)
            {
                for (int k = 0; k < 3; ++k)
                {
                    loads[6*b + k] -= rhoF.value()*volume[b]*g[k];
                }
            }
            double change = 0;
            if (sharp)
            {
                // the sharp forcing's loads respond to the target strongly on coarse grids:
                // the iteration under-relaxed (Aitken's factor after the first corrector)
                check
                (
                    talus_cfd_set_trial_relaxed(h, nBodies, loads.data(), dt, 0.5, &change),
                    "talus_cfd_set_trial_relaxed"
                );
            }
            else
            {
                check
                (
                    talus_cfd_set_trial(h, nBodies, loads.data(), dt, &change),
                    "talus_cfd_set_trial"
                );
            }
            times.loads += since(t0);
            Info<< "pimpleTalusFoam: trial velocity change " << change << endl;
        }

        // 4. the DEM over the step, the loads frozen
        t0 = std::chrono::steady_clock::now();
        check(talus_cfd_set_loads(h, nBodies, loads.data()), "talus_cfd_set_loads");
        check(talus_cfd_advance(h, dt), "talus_cfd_advance");
        times.dem += since(t0);
        ++steps;
        const uint64_t sum = talus_cfd_checksum(h);
        const scalar hi = scalar(sum >> 32), lo = scalar(sum & 0xffffffffu);
        if
        (
            returnReduce(hi, maxOp<scalar>()) != returnReduce(hi, minOp<scalar>())
         || returnReduce(lo, maxOp<scalar>()) != returnReduce(lo, minOp<scalar>())
        )
        {
            FatalErrorInFunction << "the processors' copies of the DEM differ at t = "
                << runTime.timeName() << exit(FatalError);
        }

        std::vector<int64_t> ids(nBodies);
        std::vector<double> x(3*nBodies), v(3*nBodies), w(3*nBodies);
        check
        (
            talus_cfd_body_states(h, nBodies, ids.data(), x.data(), v.data(), w.data()),
            "talus_cfd_body_states"
        );
        checkOnMirrorPlanes(ids, x, volume, runTime.value());
        if (bodiesOut.valid())
        {
            for (label b = 0; b < nBodies; ++b)
            {
                OFstream& os = bodiesOut();
                os << runTime.value() << ' ' << label(ids[b]);
                for (const std::vector<double>* q : {&x, &v, &w})
                {
                    for (int k = 0; k < 3; ++k)
                    {
                        os << ' ' << (*q)[3*b + k];
                    }
                }
                for (int k = 0; k < 6; ++k)
                {
                    os << ' ' << loads[6*b + k];
                }
                os << nl;
            }
            bodiesOut().flush();
        }
        if (nBodies > 0)
        {
            Info<< "pimpleTalusFoam: body " << label(ids[0]) << " at (" << x[0] << ' ' << x[1]
                << ' ' << x[2] << ") velocity (" << v[0] << ' ' << v[1] << ' ' << v[2]
                << ") fluid force (" << loads[0] << ' ' << loads[1] << ' ' << loads[2] << ")"
                << endl;
        }

        Info<< "pimpleTalusFoam: mean velocity "
            << gSum(U.primitiveField()*mesh.V().field())/gSum(mesh.V().field()) << endl;
        if (runTime.writeTime() && Pstream::master())
        {
            check(talus_cfd_snapshot(h), "talus_cfd_snapshot");
        }
        runTime.write();
        runTime.printExecutionTime(Info);
    }

    const double total = since(runStart);
    Info<< "pimpleTalusFoam: " << steps << " steps in " << total << " s; per step "
        << total/max(steps, label(1)) << " s, of which the coupling's: lambda "
        << times.lambda/max(steps, label(1)) << " s, forcing " << times.forcing/max(steps, label(1))
        << " s, loads " << times.loads/max(steps, label(1)) << " s, DEM "
        << times.dem/max(steps, label(1)) << " s (this processor)" << endl;
    if (Pstream::master())
    {
        check(talus_cfd_finish(h), "talus_cfd_finish");
    }
    talus_cfd_destroy(h);
    Info<< "End\n" << endl;
    return 0;
}
