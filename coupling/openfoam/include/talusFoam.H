/*---------------------------------------------------------------------------*\
    talusFoam.H: what the Talus applications share (coupling/openfoam, GPL-3):
    stopping with Talus's message, and giving Talus an OpenFOAM mesh.
\*---------------------------------------------------------------------------*/

#ifndef talusFoam_H
#define talusFoam_H

#include "fvCFD.H"
#include "talus_cfd.h"

namespace talusFoam
{

// Stops with Talus's last error message.
inline void check(int32_t status, const char* what)
{
    if (status != TALUS_CFD_OK)
    {
        char msg[4096];
        talus_cfd_last_error(msg, sizeof msg);
        FatalErrorInFunction << what << ": " << msg << Foam::exit(Foam::FatalError);
    }
}

// The mesh as OpenFOAM holds it (points, faces as offsets into point labels, owner,
// neighbour; label is int32 in Debian's build), given to Talus.
inline void giveMesh(TalusCfd* h, const Foam::fvMesh& mesh)
{
    const Foam::pointField& points = mesh.points();
    const Foam::faceList& faces = mesh.faces();
    Foam::List<int32_t> offsets(faces.size() + 1);
    Foam::DynamicList<int32_t> facePoints;
    offsets[0] = 0;
    forAll(faces, facei)
    {
        for (const Foam::label p : faces[facei])
        {
            facePoints.append(p);
        }
        offsets[facei + 1] = facePoints.size();
    }
    check
    (
        talus_cfd_set_mesh
        (
            h,
            points.size(),
            reinterpret_cast<const double*>(points.cdata()),
            faces.size(),
            offsets.cdata(),
            facePoints.cdata(),
            mesh.faceOwner().cdata(),
            mesh.faceNeighbour().size(),
            mesh.faceNeighbour().cdata()
        ),
        "talus_cfd_set_mesh"
    );
}

} // namespace talusFoam

#endif
