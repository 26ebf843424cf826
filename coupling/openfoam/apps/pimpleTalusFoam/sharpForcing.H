/*---------------------------------------------------------------------------*\
    sharpForcing.H: pimpleTalusFoam's sharp immersed-boundary forcing
    (coupling/openfoam, GPL-3.0-or-later; written for Talus against OpenFOAM's
    libraries). The method: docs/cfd-coupling.md, "The sharp forcing".

    Where the blend forcing makes a covered cell the lambda-weighted mix of the
    body's and the fluid's velocity, whose no-slip surface then lies some
    fraction of a cell inside the body (a fraction that depends on the flow),
    this forcing puts the no-slip condition on the true surface to second order,
    in the manner of Fadlun et al. (2000) along the mesh's lines:

      - a cell whose centre is inside a body (a solid cell) moves with it;
      - a fluid cell beside a solid cell (an interface cell) takes, along each
        line from a solid neighbour's centre through its own, the quadratic
        interpolation through the body's velocity where the line crosses the
        surface (distance t from the centre), the opposite neighbour j's U_j and
        the next cell's U_k beyond it (U_k explicit, from the last solution;
        across a processor or cyclic patch from the other side); linear through
        the surface and U_j where no fluid k is, the surface's velocity alone
        where no fluid j is; the lines weighted by
        1/t^2, i.e. by the square of their alignment with the surface's normal.
        (Linear interpolation alone gets the velocity normal to the surface,
        which grows as the square of the distance, wrong to first order: K of
        Zick & Homsy's array came out 6 % high at 12 cells per diameter, against
        1 % with the quadratic.)

    These rows replace the cells' momentum equations in the predictor, solved
    implicitly with the rest (after a few local Gauss-Seidel passes near the
    bodies, where the changed rows put the initial residual); the force density
    the cells took is the residual of their own (unforced) momentum equation at
    the result, f = A U - H + grad p, which the pressure correction then sees
    explicitly, as for the blend.
\*---------------------------------------------------------------------------*/

#ifndef sharpForcing_H
#define sharpForcing_H

#include "fvCFD.H"
#include "cyclicPolyPatch.H"
#include "processorPolyPatch.H"
#include "talusFoam.H"

#include <vector>

namespace talusFoam
{

class SharpForcing
{
    // One line of an interface cell: its partner across an internal face or a coupled patch
    // face, the partner's weight, where the line crosses the surface and the body's weight
    struct Term
    {
        label face = -1;
        label patch = -1;
        label patchFace = -1;
        scalar coeff = 0;
        point wall = Zero;
        scalar wallWeight = 0;
        label body = -1;
        // the next cell along the line beyond the partner (quadratic interpolation, its
        // velocity explicit): a local cell, or a coupled patch face of the partner
        label cell2 = -1;
        label patch2 = -1;
        label patchFace2 = -1;
        // true: the value is the cell beyond the partner across coupled face (patch2,
        // patchFace2) (received from the other side); false: the cell across that face of the
        // local partner
        bool across = false;
        scalar coeff2 = 0;
    };

    // A replaced row: a solid cell (no terms: the body's velocity at its centre) or an
    // interface cell
    struct Row
    {
        label cell;
        label body;
        std::vector<Term> terms;
    };

    const fvMesh& mesh_;
    std::vector<Row> rows_;
    // the replaced rows' cells and the fluid cells within bandRings_ of them (smoothNear)
    std::vector<label> near_;
    static constexpr int bandRings_ = 4;
    static constexpr int bandPasses_ = 4;
    // per coupled patch face: the fluid cell beyond its face cell along a line that comes in
    // through the face (-1: none), and that cell's distance along the line
    List<labelList> beyondCell_;
    List<scalarField> beyondH_;
    label nSolid_ = 0;
    label nInterface_ = 0;

    // the body's rigid velocity at p (x, v, w: 3 per body)
    static vector rigid
    (
        label b, const point& p, const std::vector<double>& x, const std::vector<double>& v,
        const std::vector<double>& w
    )
    {
        const vector xb(x[3*b], x[3*b + 1], x[3*b + 2]);
        const vector vb(v[3*b], v[3*b + 1], v[3*b + 2]);
        const vector wb(w[3*b], w[3*b + 1], w[3*b + 2]);
        return vb + (wb ^ (p - xb));
    }

    // For each coupled patch, a per-face list as the other side holds it: received from the
    // neighbour processor, or the neighbour patch's of a cyclic
    template<class T>
    List<Field<T>> fromOtherSide(const List<Field<T>>& mine) const
    {
        const polyBoundaryMesh& pbm = mesh_.boundaryMesh();
        List<Field<T>> theirs(pbm.size());
        PstreamBuffers bufs(Pstream::commsTypes::nonBlocking);
        forAll(pbm, p)
        {
            if (isA<processorPolyPatch>(pbm[p]))
            {
                const processorPolyPatch& pp = refCast<const processorPolyPatch>(pbm[p]);
                UOPstream to(pp.neighbProcNo(), bufs);
                to << mine[p];
            }
        }
        bufs.finishedSends();
        forAll(pbm, p)
        {
            if (isA<processorPolyPatch>(pbm[p]))
            {
                const processorPolyPatch& pp = refCast<const processorPolyPatch>(pbm[p]);
                UIPstream from(pp.neighbProcNo(), bufs);
                from >> theirs[p];
            }
            else if (isA<cyclicPolyPatch>(pbm[p]))
            {
                theirs[p] = mine[refCast<const cyclicPolyPatch>(pbm[p]).neighbPatchID()];
            }
        }
        return theirs;
    }

    // Per coupled patch, U in the cells across its faces (a cyclic's patch values are face
    // values, not these)
    List<vectorField> neighbourValues(const volVectorField& U) const
    {
        List<vectorField> nbrU(U.boundaryField().size());
        forAll(nbrU, p)
        {
            if (U.boundaryField()[p].coupled())
            {
                nbrU[p] = U.boundaryField()[p].patchNeighbourField();
            }
        }
        return nbrU;
    }

    // Walks the faces of cell i in M's row i, in the cell's face order: internal(a, j) for an
    // internal face, a its coefficient in the row (upper where i owns the face, else lower) and
    // j the cell across it; onPatch(q, k) for face k of a patch q that carries coefficients (an
    // empty patch carries none)
    template<class Matrix, class Internal, class OnPatch>
    void forEachFace(Matrix& M, label i, Internal internal, OnPatch onPatch) const
    {
        const labelUList& own = mesh_.owner();
        const labelUList& nei = mesh_.neighbour();
        const label nInternal = mesh_.nInternalFaces();
        const polyBoundaryMesh& pbm = mesh_.boundaryMesh();
        for (const label f : mesh_.cells()[i])
        {
            if (f < nInternal)
            {
                if (own[f] == i)
                {
                    internal(M.upper()[f], nei[f]);
                }
                else
                {
                    internal(M.lower()[f], own[f]);
                }
                continue;
            }
            const label q = pbm.whichPatch(f);
            const label k = f - pbm[q].start();
            if (k < M.internalCoeffs()[q].size())
            {
                onPatch(q, k);
            }
        }
    }

    // Gauss-Seidel passes of M over the replaced rows' cells and the fluid cells within
    // bandRings_ cells of them, outwards and inwards in turn (bandPasses_ of them, an even
    // number, so that the last ends on the rows), before the solver starts from U. The rows'
    // targets change every step (the bodies move) and every corrector (the body iteration),
    // so the predictor's residual gathers there; these passes take it out over a few
    // thousand cells instead of the solver's sweeps over the whole mesh (docs/cfd-coupling.md,
    // "The sharp forcing"). The solution of M U = b is unchanged. Values across processor and
    // cyclic faces (nbrU) are held at their start.
    void smoothNear
    (
        const fvVectorMatrix& M, volVectorField& U, const List<vectorField>& nbrU
    ) const
    {
        const scalarField& diag = M.diag();
        const vectorField& source = M.source();
        vectorField& u = U.primitiveFieldRef();
        const label n = label(near_.size());
        for (int pass = 0; pass < bandPasses_; ++pass)
        {
            for (label c = 0; c < n; ++c)
            {
                const label i = near_[pass % 2 == 0 ? c : n - 1 - c];
                vector s = source[i];
                vector d = diag[i]*vector::one;
                forEachFace
                (
                    M, i,
                    [&](const scalar a, const label j) { s -= a*u[j]; },
                    [&](const label q, const label k)
                    {
                        d += M.internalCoeffs()[q][k];
                        s += U.boundaryField()[q].coupled()
                          ? vector(cmptMultiply(M.boundaryCoeffs()[q][k], nbrU[q][k]))
                          : M.boundaryCoeffs()[q][k];
                    }
                );
                u[i] = cmptDivide(s, d);
            }
        }
        U.correctBoundaryConditions();
    }

public:
    explicit SharpForcing(const fvMesh& mesh)
    :
        mesh_(mesh)
    {}

    label nSolid() const { return nSolid_; }
    label nInterface() const { return nInterface_; }

    // The rows for the bodies where they are now (after talus_cfd_begin_step; lambda the
    // true bodies', every cell whose centre is inside a body has lambda > 0)
    void update(TalusCfd* h, const volScalarField& lambda)
    {
        const label nCells = mesh_.nCells();
        const volVectorField& C = mesh_.C();
        const labelUList& own = mesh_.owner();
        const labelUList& nei = mesh_.neighbour();
        const label nInternal = mesh_.nInternalFaces();
        const polyBoundaryMesh& pbm = mesh_.boundaryMesh();

        // the solid cells: centres inside a body
        std::vector<label> cand;
        std::vector<double> pts;
        forAll(lambda, i)
        {
            if (lambda[i] > 0)
            {
                cand.push_back(i);
                for (direction k = 0; k < 3; ++k)
                {
                    pts.push_back(C[i][k]);
                }
            }
        }
        std::vector<int32_t> inBody(cand.size(), -1);
        check
        (
            talus_cfd_inside(h, label(cand.size()), pts.data(), inBody.data()),
            "talus_cfd_inside"
        );
        labelList solid(nCells, -1);
        for (size_t k = 0; k < cand.size(); ++k)
        {
            solid[cand[k]] = inBody[k];
        }
        // the neighbours' across coupled patches (processors, cyclics)
        volScalarField solidField
        (
            IOobject("talusSolid", mesh_.time().timeName(), mesh_),
            mesh_,
            dimensionedScalar("none", dimless, -1.0)
        );
        forAll(solid, i)
        {
            solidField[i] = solid[i];
        }
        solidField.correctBoundaryConditions();
        List<scalarField> nbrSolid(pbm.size());
        List<vectorField> nbrDelta(pbm.size());
        forAll(mesh_.boundary(), p)
        {
            if (mesh_.boundary()[p].coupled())
            {
                nbrSolid[p] = solidField.boundaryField()[p].patchNeighbourField();
                nbrDelta[p] = mesh_.boundary()[p].delta();
            }
        }

        // the neighbours of cell i: centre, solid body (-1: fluid), and the face that joins them
        struct Nbr
        {
            point x;
            label solid;
            label face;
            label patch;
            label patchFace;
            label cell; // across an internal face; -1 across a coupled one
        };
        auto neighbours = [&](label i)
        {
            std::vector<Nbr> out;
            for (const label f : mesh_.cells()[i])
            {
                if (f < nInternal)
                {
                    const label j = own[f] == i ? nei[f] : own[f];
                    out.push_back({C[j], solid[j], f, -1, -1, j});
                }
                else
                {
                    const label p = pbm.whichPatch(f);
                    if (mesh_.boundary()[p].coupled())
                    {
                        const label k = f - pbm[p].start();
                        out.push_back
                        (
                            {C[i] + nbrDelta[p][k], label(nbrSolid[p][k]), -1, p, k, -1}
                        );
                    }
                }
            }
            return out;
        };
        // the fluid neighbour in nb (of the cell centred at x0) best aligned with e, within
        // 0.9 of it (internal faces only when asked), or null
        auto aligned = [](const std::vector<Nbr>& nb, const point& x0, const vector& e, bool internal)
        {
            const Nbr* best = nullptr;
            scalar align = 0.9;
            for (const Nbr& m : nb)
            {
                const vector d = m.x - x0;
                const scalar a = (d & e)/mag(d);
                if (m.solid < 0 && (!internal || m.face >= 0) && a > align)
                {
                    align = a;
                    best = &m;
                }
            }
            return best;
        };

        // the cells beyond the coupled patches' face cells, for lines from the other side
        beyondCell_.setSize(pbm.size());
        beyondH_.setSize(pbm.size());
        forAll(mesh_.boundary(), p)
        {
            const labelUList& fc = mesh_.boundary()[p].faceCells();
            beyondCell_[p].setSize(mesh_.boundary()[p].coupled() ? fc.size() : 0, -1);
            beyondH_[p].setSize(beyondCell_[p].size(), 0);
            forAll(beyondCell_[p], k)
            {
                const label j = fc[k];
                if (solid[j] >= 0)
                {
                    continue;
                }
                const vector e = -nbrDelta[p][k]/mag(nbrDelta[p][k]);
                const std::vector<Nbr> nb = neighbours(j);
                if (const Nbr* m = aligned(nb, C[j], e, true))
                {
                    beyondCell_[p][k] = m->cell;
                    beyondH_[p][k] = (m->x - C[j]) & e;
                }
            }
        }
        const List<scalarField> otherH = fromOtherSide(beyondH_);

        rows_.clear();
        nSolid_ = 0;
        nInterface_ = 0;
        // the interface cells: fluid cells with a solid neighbour; one ray per solid neighbour
        std::vector<label> ifCells;
        std::vector<std::vector<Nbr>> ifNbrs;
        std::vector<double> origins, dirs;
        std::vector<scalar> lengths;
        for (label i = 0; i < nCells; ++i)
        {
            if (solid[i] >= 0)
            {
                rows_.push_back({i, solid[i], {}});
                ++nSolid_;
                continue;
            }
            // only cells near a body can have a solid neighbour
            bool near = lambda[i] > 0;
            std::vector<Nbr> nb;
            if (!near)
            {
                for (const label f : mesh_.cells()[i])
                {
                    if (f < nInternal)
                    {
                        near = near || lambda[own[f] == i ? nei[f] : own[f]] > 0;
                    }
                    else
                    {
                        const label p = pbm.whichPatch(f);
                        near = near
                         || (mesh_.boundary()[p].coupled() && nbrSolid[p][f - pbm[p].start()] >= 0);
                    }
                }
            }
            if (!near)
            {
                continue;
            }
            nb = neighbours(i);
            bool beside = false;
            for (const Nbr& n : nb)
            {
                if (n.solid >= 0)
                {
                    beside = true;
                    const vector d = C[i] - n.x;
                    const scalar l = mag(d);
                    for (direction k = 0; k < 3; ++k)
                    {
                        origins.push_back(C[i][k]);
                        dirs.push_back(-d[k]/l);
                    }
                    lengths.push_back(l);
                }
            }
            if (beside)
            {
                ifCells.push_back(i);
                ifNbrs.push_back(nb);
            }
        }
        const label nRays = label(lengths.size());
        std::vector<double> t(nRays, 0);
        std::vector<int32_t> hit(nRays, -1);
        // the longest line bounds the search (each crossing is then checked against its own)
        scalar maxL = 0;
        for (const scalar l : lengths)
        {
            maxL = max(maxL, l);
        }
        check
        (
            talus_cfd_ray_entry(h, nRays, origins.data(), dirs.data(), maxL, t.data(), hit.data()),
            "talus_cfd_ray_entry"
        );

        label ray = 0;
        for (size_t c = 0; c < ifCells.size(); ++c)
        {
            const label i = ifCells[c];
            Row row{i, -1, {}};
            std::vector<scalar> weight;
            scalar best = -1;
            for (const Nbr& n : ifNbrs[c])
            {
                if (n.solid < 0)
                {
                    continue;
                }
                const vector e = (C[i] - n.x)/mag(C[i] - n.x);
                const scalar l = lengths[ray];
                // the crossing lies between the two centres; a miss is round-off at a corner
                const bool within = hit[ray] >= 0 && t[ray] <= l;
                const scalar tc = within ? t[ray] : l;
                const label body = within ? label(hit[ray]) : n.solid;
                ++ray;
                Term term;
                term.wall = C[i] - tc*e;
                term.body = body;
                // the partner: the fluid neighbour best aligned with e
                if (const Nbr* m = aligned(ifNbrs[c], C[i], e, false))
                {
                    term.face = m->face;
                    term.patch = m->patch;
                    term.patchFace = m->patchFace;
                    term.coeff = (m->x - C[i]) & e;
                }
                const scalar wk = 1/sqr(max(tc, 1e-3*l));
                // beyond a local partner, the next fluid cell along the line
                scalar h2 = -1;
                if (term.face >= 0)
                {
                    const label j = own[term.face] == i ? nei[term.face] : own[term.face];
                    const std::vector<Nbr> nb = neighbours(j);
                    if (const Nbr* m = aligned(nb, C[j], e, false))
                    {
                        h2 = (m->x - C[j]) & e;
                        term.cell2 = m->cell;
                        term.patch2 = m->patch;
                        term.patchFace2 = m->patchFace;
                    }
                }
                if (term.patch >= 0 && otherH[term.patch][term.patchFace] > 0)
                {
                    // the partner is across a coupled face: the cell beyond it is the other
                    // side's
                    h2 = otherH[term.patch][term.patchFace];
                    term.patch2 = term.patch;
                    term.patchFace2 = term.patchFace;
                    term.across = true;
                }
                if (h2 > 0)
                {
                    // Lagrange through the wall (0), the partner (s1) and the next (s2), at t
                    const scalar s1 = tc + term.coeff, s2 = s1 + h2;
                    term.wallWeight = (tc - s1)*(tc - s2)/(s1*s2);
                    term.coeff = tc*(tc - s2)/(s1*(s1 - s2));
                    term.coeff2 = tc*(tc - s1)/(s2*(s2 - s1));
                }
                else if (term.face >= 0 || term.patch >= 0)
                {
                    term.coeff = tc/(tc + term.coeff);
                    term.wallWeight = 1 - term.coeff;
                }
                else
                {
                    term.coeff = 0;
                    term.wallWeight = 1;
                }
                if (wk > best)
                {
                    best = wk;
                    row.body = body;
                }
                weight.push_back(wk);
                row.terms.push_back(term);
            }
            scalar sum = 0;
            for (const scalar wk : weight)
            {
                sum += wk;
            }
            for (size_t k = 0; k < row.terms.size(); ++k)
            {
                row.terms[k].coeff *= weight[k]/sum;
                row.terms[k].coeff2 *= weight[k]/sum;
                row.terms[k].wallWeight *= weight[k]/sum;
            }
            rows_.push_back(row);
            ++nInterface_;
        }

        // the cells smoothNear works on: the replaced rows', then rings of fluid cells around
        // them across internal faces, outwards
        near_.clear();
        labelList seen(nCells, 0);
        for (const Row& row : rows_)
        {
            seen[row.cell] = 1;
            near_.push_back(row.cell);
        }
        size_t ringStart = 0;
        for (int r = 0; r < bandRings_; ++r)
        {
            const size_t ringEnd = near_.size();
            for (size_t c = ringStart; c < ringEnd; ++c)
            {
                const label i = near_[c];
                for (const label fc : mesh_.cells()[i])
                {
                    const label j = fc < nInternal ? (own[fc] == i ? nei[fc] : own[fc]) : -1;
                    if (j >= 0 && !seen[j])
                    {
                        seen[j] = 1;
                        near_.push_back(j);
                    }
                }
            }
            ringStart = ringEnd;
        }
    }

    // Replaces the rows of the solid and interface cells in M (the momentum equation with
    // its pressure gradient): x the bodies' centres, v and w their target velocity and spin;
    // then starts U near the bodies from local passes of the result (smoothNear)
    void apply
    (
        fvVectorMatrix& M, volVectorField& U, const std::vector<double>& x,
        const std::vector<double>& v, const std::vector<double>& w
    ) const
    {
        const volVectorField& C = mesh_.C();
        const labelUList& own = mesh_.owner();
        // the velocities beyond the other sides' partners, explicit
        List<vectorField> beyondU(beyondCell_.size());
        forAll(beyondCell_, p)
        {
            beyondU[p].setSize(beyondCell_[p].size(), Zero);
            forAll(beyondCell_[p], k)
            {
                if (beyondCell_[p][k] >= 0)
                {
                    beyondU[p][k] = U[beyondCell_[p][k]];
                }
            }
        }
        const List<vectorField> acrossU = fromOtherSide(beyondU);
        const List<vectorField> nbrU = neighbourValues(U);
        scalarField& lower = M.lower();
        scalarField& upper = M.upper();
        scalarField& diag = M.diag();
        vectorField& source = M.source();
        for (const Row& row : rows_)
        {
            const label i = row.cell;
            const scalar D = diag[i] > 0 ? diag[i] : mesh_.V()[i]/mesh_.time().deltaTValue();
            diag[i] = D;
            forEachFace
            (
                M, i,
                [](scalar& a, label) { a = 0; },
                [&](const label q, const label k)
                {
                    M.internalCoeffs()[q][k] = Zero;
                    M.boundaryCoeffs()[q][k] = Zero;
                }
            );
            vector s = Zero;
            if (row.terms.empty())
            {
                s = D*rigid(row.body, C[i], x, v, w);
            }
            for (const Term& t : row.terms)
            {
                s += D*t.wallWeight*rigid(t.body, t.wall, x, v, w);
                if (t.cell2 >= 0)
                {
                    s += D*t.coeff2*U[t.cell2];
                }
                else if (t.patch2 >= 0)
                {
                    s += D*t.coeff2*
                    (
                        t.across
                      ? acrossU[t.patch2][t.patchFace2]
                      : nbrU[t.patch2][t.patchFace2]
                    );
                }
                if (t.face >= 0)
                {
                    (own[t.face] == i ? upper : lower)[t.face] -= D*t.coeff;
                }
                else if (t.patch >= 0)
                {
                    // a coupled neighbour's coefficient in the row is minus boundaryCoeffs
                    M.boundaryCoeffs()[t.patch][t.patchFace] += D*t.coeff*vector::one;
                }
            }
            source[i] = s;
        }
        smoothNear(M, U, nbrU);
    }

    // The force density the replaced cells took: the residual of their own momentum
    // equation UEqn (without the pressure gradient) at U, (M U - b)/V + grad p, evaluated on
    // those cells alone; zero elsewhere
    void forceDensity
    (
        const fvVectorMatrix& UEqn, const volVectorField& U, const volVectorField& gradP,
        volVectorField& f
    ) const
    {
        const scalarField& diag = UEqn.diag();
        const vectorField& source = UEqn.source();
        const List<vectorField> nbrU = neighbourValues(U);
        f.primitiveFieldRef() = Zero;
        for (const Row& row : rows_)
        {
            const label i = row.cell;
            vector r = diag[i]*U[i] - source[i];
            forEachFace
            (
                UEqn, i,
                [&](const scalar a, const label j) { r += a*U[j]; },
                [&](const label q, const label k)
                {
                    r += cmptMultiply(UEqn.internalCoeffs()[q][k], U[i]);
                    if (U.boundaryField()[q].coupled())
                    {
                        r -= cmptMultiply(UEqn.boundaryCoeffs()[q][k], nbrU[q][k]);
                    }
                    else
                    {
                        r -= UEqn.boundaryCoeffs()[q][k];
                    }
                }
            );
            f[i] = r/mesh_.V()[i] + gradP[i];
        }
        f.correctBoundaryConditions();
    }

    // Per body, this processor's sum of q V over the replaced cells and its moment about the
    // body's centre (6 per body)
    std::vector<double> partialSums
    (
        const volVectorField& q, const std::vector<double>& x, label nBodies
    ) const
    {
        std::vector<double> out(6*nBodies, 0.0);
        const volVectorField& C = mesh_.C();
        for (const Row& row : rows_)
        {
            const label b = row.body;
            const vector F = q[row.cell]*mesh_.V()[row.cell];
            const vector T = (C[row.cell] - vector(x[3*b], x[3*b + 1], x[3*b + 2])) ^ F;
            for (direction k = 0; k < 3; ++k)
            {
                out[6*b + k] += F[k];
                out[6*b + 3 + k] += T[k];
            }
        }
        return out;
    }
};

} // namespace talusFoam

#endif
