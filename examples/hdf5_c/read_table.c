/* Reads an HDF5 contact table with the HDF5 C library alone (no Python, no JSON parser) and
 * prints its format version, profile names, shear modulus and the geometry of slot 0 at one
 * pose node (docs/FORMAT.md, "HDF5 for C and Fortran").
 *
 * Build and run (Debian: apt-get install libhdf5-dev; tests/test_hdf5_c_reader.py does this):
 *     h5cc -std=c99 -O2 examples/hdf5_c/read_table.c -o read_table
 *     ./read_table tables/S1002_UIC60.h5 ITY IROLL IYAW
 * (or cc ... $(pkg-config --cflags --libs hdf5)). ITY, IROLL, IYAW are 0-based node indices.
 * The pose fields are (ty_eff, roll, yaw, slot) in C order: element [i][j][k][s] of
 * gap[nty][nroll][nyaw][nslot]; Fortran sees the same array as gap(nslot, nyaw, nroll, nty).
 * The first axis is the sheared ty_eff = ty + pose_shear * roll (root attribute pose_shear,
 * m/rad): node [i][j][k] is the pose ty = ty_eff[i] - pose_shear * roll[j].
 * Exit code 0, 1 on a wrong command line, 2 if the file is not a readable table.
 */
#include <stdio.h>
#include <stdlib.h>

#include <hdf5.h>

#define TEXT_MAX 256

static int fail(const char *what)
{
    fprintf(stderr, "read_table: cannot read %s\n", what);
    return 2;
}

/* A fixed-length text attribute `name` of object `path` into buf (NUL-terminated). */
static int read_text(hid_t file, const char *path, const char *name, char *buf)
{
    hid_t attr = H5Aopen_by_name(file, path, name, H5P_DEFAULT, H5P_DEFAULT);
    if (attr < 0)
        return -1;
    hid_t mem = H5Tcopy(H5T_C_S1);
    H5Tset_size(mem, TEXT_MAX);
    H5Tset_strpad(mem, H5T_STR_NULLTERM);
    H5Tset_cset(mem, H5T_CSET_UTF8);
    herr_t rc = H5Aread(attr, mem, buf);
    H5Tclose(mem);
    H5Aclose(attr);
    return rc < 0 ? -1 : 0;
}

/* A numeric attribute `name` of object `path`, converted to the memory type `type`. */
static int read_number(hid_t file, const char *path, const char *name, hid_t type, void *out)
{
    hid_t attr = H5Aopen_by_name(file, path, name, H5P_DEFAULT, H5P_DEFAULT);
    if (attr < 0)
        return -1;
    herr_t rc = H5Aread(attr, type, out);
    H5Aclose(attr);
    return rc < 0 ? -1 : 0;
}

/* One element of dataset `path` at index `at` (rank of the dataset), as `type`. */
static int read_element(hid_t file, const char *path, const hsize_t *at, hid_t type, void *out)
{
    hid_t dset = H5Dopen2(file, path, H5P_DEFAULT);
    if (dset < 0)
        return -1;
    hid_t space = H5Dget_space(dset);
    hsize_t one[4] = {1, 1, 1, 1};
    hid_t mem = H5Screate_simple(1, one, NULL);
    herr_t rc = H5Sselect_hyperslab(space, H5S_SELECT_SET, at, NULL, one, NULL);
    if (rc >= 0)
        rc = H5Dread(dset, type, mem, space, H5P_DEFAULT, out);
    H5Sclose(mem);
    H5Sclose(space);
    H5Dclose(dset);
    return rc < 0 ? -1 : 0;
}

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: %s TABLE.h5 ITY IROLL IYAW\n", argv[0]);
        return 1;
    }
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* errors are reported below, not as a stack */
    hid_t file = H5Fopen(argv[1], H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file < 0)
        return fail(argv[1]);

    long long version;
    signed char complete; /* int8: 1 = a complete table */
    char wheel[TEXT_MAX], rail[TEXT_MAX];
    double G, shear;
    if (read_number(file, "/", "format_version", H5T_NATIVE_LLONG, &version) < 0
        || read_number(file, "/", "pose_shear", H5T_NATIVE_DOUBLE, &shear) < 0
        || read_number(file, "/", "complete", H5T_NATIVE_SCHAR, &complete) < 0
        || read_text(file, "/", "wheel", wheel) < 0 || read_text(file, "/", "rail", rail) < 0
        || read_number(file, "/material", "G", H5T_NATIVE_DOUBLE, &G) < 0)
        return fail("the root attributes");
    if (!complete)
        return fail("an incomplete table");

    /* the node counts: the shape of any pose field */
    hsize_t shape[4];
    hid_t dset = H5Dopen2(file, "/pose/gap", H5P_DEFAULT);
    if (dset < 0)
        return fail("/pose/gap");
    hid_t space = H5Dget_space(dset);
    int rank = H5Sget_simple_extent_ndims(space);
    if (rank == 4)
        H5Sget_simple_extent_dims(space, shape, NULL);
    H5Sclose(space);
    H5Dclose(dset);
    if (rank != 4)
        return fail("/pose/gap as (ty_eff, roll, yaw, slot)");

    hsize_t node[4] = {0, 0, 0, 0}; /* ty_eff, roll, yaw, slot 0 */
    for (int d = 0; d < 3; d++) {
        long v = strtol(argv[2 + d], NULL, 10);
        if (v < 0 || (hsize_t)v >= shape[d]) {
            fprintf(stderr, "read_table: index %ld outside 0..%llu\n", v,
                    (unsigned long long)shape[d] - 1);
            return 1;
        }
        node[d] = (hsize_t)v;
    }
    double ty_eff, roll, yaw, gap, gamma, r;
    unsigned char valid;
    if (read_element(file, "/pose/ty_eff", &node[0], H5T_NATIVE_DOUBLE, &ty_eff) < 0
        || read_element(file, "/pose/roll", &node[1], H5T_NATIVE_DOUBLE, &roll) < 0
        || read_element(file, "/pose/yaw", &node[2], H5T_NATIVE_DOUBLE, &yaw) < 0
        || read_element(file, "/pose/valid", node, H5T_NATIVE_UCHAR, &valid) < 0
        || read_element(file, "/pose/gap", node, H5T_NATIVE_DOUBLE, &gap) < 0
        || read_element(file, "/pose/gamma", node, H5T_NATIVE_DOUBLE, &gamma) < 0
        || read_element(file, "/pose/r", node, H5T_NATIVE_DOUBLE, &r) < 0)
        return fail("the pose fields");
    H5Fclose(file);

    printf("format_version %lld\n", version);
    printf("wheel %s\n", wheel);
    printf("rail %s\n", rail);
    printf("G %.17g\n", G);
    printf("nodes %llu %llu %llu slots %llu\n", (unsigned long long)shape[0],
           (unsigned long long)shape[1], (unsigned long long)shape[2],
           (unsigned long long)shape[3]);
    printf("shear %.17g\n", shear);
    printf("ty_eff %.17g roll %.17g yaw %.17g\n", ty_eff, roll, yaw);
    printf("ty %.17g\n", ty_eff - shear * roll);
    printf("slot 0 valid %d gap %.17g gamma %.17g r %.17g\n", valid, gap, gamma, r);
    return 0;
}
