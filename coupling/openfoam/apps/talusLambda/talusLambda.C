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
#include "talusFoam.H"

using talusFoam::check;
using talusFoam::giveMesh;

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

    giveMesh(h, mesh);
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
