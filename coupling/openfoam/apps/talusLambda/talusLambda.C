/*---------------------------------------------------------------------------*\
    talusLambda: the solid fraction of a Talus scene's bodies on an OpenFOAM
    case's mesh, through the Talus C interface (libtalus_cfd). Gives the mesh
    to Talus, writes the field `lambda` at the start time and prints
    sum(lambda V) against the bodies' volume, per processor and in total.

    Part of Talus's OpenFOAM coupling (coupling/openfoam). Licence: GPL-3.0-or-later,
    as OpenFOAM, which it links.

    Usage: talusLambda SCENE.toml [-case DIR] [-parallel]
\*---------------------------------------------------------------------------*/

#include "fvCFD.H"
#include "talus_cfd.h"

// Stops with Talus's last error message.
static void check(int32_t status, const char* what)
{
    if (status != TALUS_CFD_OK)
    {
        char msg[2048];
        talus_cfd_last_error(msg, sizeof msg);
        FatalErrorInFunction << what << ": " << msg << exit(FatalError);
    }
}

int main(int argc, char* argv[])
{
    argList::addNote("The solid fraction of a Talus scene's bodies on the mesh");
    argList::addArgument("scene");
    #include "setRootCase.H"
    #include "createTime.H"
    #include "createMesh.H"

    if (talus_cfd_abi_version() != TALUS_CFD_ABI_VERSION)
    {
        FatalErrorInFunction << "libtalus_cfd implements another interface version"
            << exit(FatalError);
    }
    const fileName scene(args[1]);
    TalusCfd* h = talus_cfd_create(scene.c_str());
    if (!h)
    {
        check(TALUS_CFD_ERROR, "talus_cfd_create");
    }

    // the mesh as OpenFOAM holds it: points, faces as offsets into point labels, owner,
    // neighbour (label is int32 in Debian's build)
    const pointField& points = mesh.points();
    const faceList& faces = mesh.faces();
    List<int32_t> offsets(faces.size() + 1);
    DynamicList<int32_t> facePoints;
    offsets[0] = 0;
    forAll(faces, facei)
    {
        for (const label p : faces[facei])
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
    check(talus_cfd_begin_step(h), "talus_cfd_begin_step");

    volScalarField lambda
    (
        IOobject("lambda", runTime.timeName(), mesh, IOobject::NO_READ, IOobject::AUTO_WRITE),
        mesh,
        dimensionedScalar(dimless, Zero)
    );
    check
    (
        talus_cfd_fill_lambda(h, mesh.nCells(), lambda.primitiveFieldRef().data()),
        "talus_cfd_fill_lambda"
    );

    const label nBodies = talus_cfd_body_count(h);
    List<double> volume(nBodies), mass(nBodies);
    check(talus_cfd_body_volumes(h, nBodies, volume.data(), mass.data()), "talus_cfd_body_volumes");
    scalar bodies = 0;
    forAll(volume, b)
    {
        bodies += volume[b];
    }
    const scalar local = sum(lambda.primitiveField()*mesh.V().field());
    const scalar total = returnReduce(local, sumOp<scalar>());
    Pout<< "talusLambda: this processor's sum(lambda V) = " << local << endl;
    Info<< "talusLambda: bodies=" << nBodies << " overlaps=" << talus_cfd_overlap_count(h)
        << " sum_lambda_V=" << total << " bodies_volume=" << bodies
        << " relative_difference=" << (total - bodies)/bodies
        << " checksum=" << talus_cfd_checksum(h) << endl;
    lambda.write();
    talus_cfd_destroy(h);
    Info<< "End" << endl;
    return 0;
}
