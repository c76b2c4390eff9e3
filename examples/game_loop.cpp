// A fixed-step game loop with three sheets, as an engine embeds the library (C++11):
//   - a flag on a pole in gusty wind (aerodynamics, a wind field callback);
//   - a cape pinned to a character the game moves (ash_set_body_pose every frame,
//     ash_pin_to_body at the cape's top edge);
//   - a tablecloth dropped on a table (contact queries: the weight the table holds).
// Each sheet has a budget (desc.max_points; the flag also a time budget per step), meshes go
// into caller-owned interleaved vertex buffers sized once (ash_mesh_capacity), and the index
// buffer is re-sent only when ash_mesh_topology changes. The frame clock is simulated, so the
// run is the same on every machine; `make test` runs it and it checks what a game relies on.
//   Build: c++ -std=c++11 -I.. game_loop.cpp -lm   (or pkg-config --cflags --libs adaptive_sheet)
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#include <cmath>
#include <cstdio>
#include <vector>

namespace {

const double kPi = 3.14159265358979323846;

// A sheet and what the game keeps for it: its GPU-side buffers and their upload counts.
struct Cloth {
    const char *name;
    ash_sheet *sheet;
    std::vector<float> vertices;   // interleaved: position, normal, uv (8 floats)
    std::vector<uint32_t> indices;
    int vertex_capacity, triangle_capacity;
    uint64_t topology;             // of the last index upload
    int index_uploads, vertex_uploads, most_points;
    int64_t deferred;              // refinements the budget made wait
};

bool check(ash_result r, const Cloth &c, const char *what)
{
    if (r == ASH_OK) return true;
    std::fprintf(stderr, "%s: %s: %s\n", c.name, what, ash_last_error(c.sheet));
    return false;
}

bool make_cloth(Cloth &c, const char *name, const ash_desc &d)
{
    c.name = name;
    c.sheet = nullptr;
    c.topology = 0;
    c.index_uploads = c.vertex_uploads = c.most_points = 0;
    c.deferred = 0;
    char msg[256];
    if (ash_desc_check(&d, msg, sizeof msg) != ASH_OK) { std::fprintf(stderr, "%s: %s\n", name, msg); return false; }
    if (ash_create(&d, &c.sheet) != ASH_OK) return false;
    // the largest mesh the desc allows: the buffers never grow while the game runs
    if (ash_mesh_capacity(&d, &c.vertex_capacity, &c.triangle_capacity) != ASH_OK) return false;
    c.vertices.assign(static_cast<size_t>(c.vertex_capacity) * 8, 0.0f);
    c.indices.assign(static_cast<size_t>(c.triangle_capacity) * 3, 0u);
    return true;
}

// The render thread's part of a frame: fill the caller's buffers, re-send indices only when the
// vertex set changed.
bool upload(Cloth &c)
{
    ash_mesh_buffers b = ash_mesh_buffers();
    b.positions = c.vertices.data();
    b.normals = c.vertices.data() + 3;
    b.uvs = c.vertices.data() + 6;
    b.stride = 8;
    b.indices = c.indices.data();
    b.vertex_capacity = c.vertex_capacity;
    b.triangle_capacity = c.triangle_capacity;
    if (!check(ash_get_mesh_into(c.sheet, &b), c, "ash_get_mesh_into")) return false;
    c.vertex_uploads++;                       // glBufferSubData(vertices) would go here
    uint64_t t = ash_mesh_topology(c.sheet);
    if (t != c.topology) { c.topology = t; c.index_uploads++; } // and glBufferData(indices) here
    return true;
}

// Gust fronts moving downwind: the wind field callback of the flag.
struct Gusts { double mean, amplitude, period; };

void gusty_wind(void *user, double t, const double pos[3], double w[3])
{
    const Gusts *g = static_cast<const Gusts *>(user);
    w[0] = g->mean * (1 + g->amplitude * std::sin(2 * kPi * (t - pos[0] / g->mean) / g->period));
    w[1] = 0;
    w[2] = 0;
}

// The character: walks round a circle and turns to face where it goes.
void character_pose(double t, double pos[3], double quat[4], double vel[3], double angvel[3])
{
    const double r = 1.0, om = 0.8;
    const double yaw = om * t + kPi / 2; // facing along the circle
    pos[0] = r * std::cos(om * t); pos[1] = r * std::sin(om * t); pos[2] = 1.4;
    vel[0] = -r * om * std::sin(om * t); vel[1] = r * om * std::cos(om * t); vel[2] = 0;
    quat[0] = std::cos(yaw / 2); quat[1] = 0; quat[2] = 0; quat[3] = std::sin(yaw / 2);
    angvel[0] = 0; angvel[1] = 0; angvel[2] = om;
}

} // namespace

int main()
{
    Gusts gusts = {6.0, 0.3, 0.8};
    Cloth flag, cape, table;

    ash_desc d = ash_desc_default();         // the flag: 0.9 x 0.6 m, hoist edge along the pole
    d.nx = 13; d.ny = 9; d.size_x = 0.9; d.size_y = 0.6; d.mass = 0.06;
    d.origin[0] = 3; d.origin[1] = 0; d.origin[2] = 1.9;
    d.axis_u[0] = 0; d.axis_u[1] = 1; d.axis_u[2] = 0;
    d.axis_v[0] = 0; d.axis_v[1] = 0; d.axis_v[2] = -1;
    d.wind[0] = gusts.mean; d.wind_drag = 1.2; d.wind_lift = 0.5;
    d.wind_fn = gusty_wind; d.wind_user = &gusts;
    d.max_points = 600;                       // the flag may spend at most 600 points
    d.step_budget = 0.008;                    // and about 8 ms of a frame on refining
    if (!make_cloth(flag, "flag", d)) return 1;
    for (int j = 0; j < d.ny; j++)             // the hoist edge held where it is
        if (!check(ash_clamp(flag.sheet, 0, j, nullptr, nullptr), flag, "ash_clamp")) return 1;

    d = ash_desc_default();                   // the cape: 0.6 x 0.9 m hanging from the shoulders
    d.nx = 8; d.ny = 11; d.size_x = 0.6; d.size_y = 0.9; d.mass = 0.15;
    d.origin[0] = 0.7; d.origin[1] = -0.25; d.origin[2] = 1.6; // behind the character at t = 0
    d.axis_u[0] = 1; d.axis_u[1] = 0; d.axis_u[2] = 0;
    d.axis_v[0] = 0; d.axis_v[1] = 0; d.axis_v[2] = -1;
    d.max_points = 500;
    if (!make_cloth(cape, "cape", d)) return 1;
    ash_body_desc body = ash_body_desc_default();
    ash_shape torso = ash_shape();
    torso.type = ASH_SHAPE_CAPSULE; torso.radius = 0.2; torso.half_height = 0.4;
    body.shapes = &torso; body.shape_count = 1;
    double pos[3], quat[4], vel[3], angvel[3];
    character_pose(0, pos, quat, vel, angvel);
    for (int k = 0; k < 3; k++) body.position[k] = pos[k];
    for (int k = 0; k < 4; k++) body.orientation[k] = quat[k];
    int character = -1;
    if (!check(ash_add_body(cape.sheet, &body, &character), cape, "ash_add_body")) return 1;
    for (int i = 0; i < d.nx; i++) {          // the top edge, pinned to the shoulders where it is
        int k = -1;
        if (!check(ash_find_point(cape.sheet, i / double(d.nx - 1), 0.0, &k), cape, "ash_find_point") ||
            !check(ash_pin_to_body(cape.sheet, k, character, nullptr), cape, "ash_pin_to_body"))
            return 1;
    }

    d = ash_desc_default();                   // the tablecloth: 1.2 m square over a 0.8 m table
    d.nx = d.ny = 12; d.size_x = d.size_y = 1.2; d.mass = 0.2;
    d.origin[0] = -3.6; d.origin[1] = -0.6; d.origin[2] = 0.85;
    d.max_points = 800;
    if (!make_cloth(table, "tablecloth", d)) return 1;
    ash_body_desc top = ash_body_desc_default();
    ash_shape slab = ash_shape();
    slab.type = ASH_SHAPE_BOX; slab.half_extents[0] = slab.half_extents[1] = 0.4; slab.half_extents[2] = 0.02;
    top.shapes = &slab; top.shape_count = 1;
    top.position[0] = -3.0; top.position[2] = 0.78;
    int table_id = -1;
    if (!check(ash_add_body(table.sheet, &top, &table_id), table, "ash_add_body")) return 1;

    // how far a pinned point of the top edge is from the character's centre: the pin keeps it
    const double top_u = 3.0 / (8 - 1);
    auto shoulder_distance = [&]() {
        double p[3], q[4];
        int k = -1;
        ash_get_body(cape.sheet, character, p, q, nullptr, nullptr);
        ash_find_point(cape.sheet, top_u, 0.0, &k);
        ash_view v = ash_get_view(cape.sheet);
        double dx = v.x[v.index[k]] - p[0], dy = v.y[v.index[k]] - p[1], dz = v.z[v.index[k]] - p[2];
        return std::sqrt(dx * dx + dy * dy + dz * dz);
    };
    const double shoulder0 = shoulder_distance();

    Cloth *cloths[3] = {&flag, &cape, &table};
    const double dt = 1.0 / 60.0;
    double accumulator = 0, game_time = 0;
    int steps = 0;
    // the frame times a game might see: mostly 60 Hz, some slow frames, one long hitch
    for (int frame = 0; steps < 60; frame++) {
        double frame_time = frame % 7 == 3 ? 0.033 : frame == 20 ? 0.1 : 1.0 / 60.0;
        accumulator += frame_time > 0.25 ? 0.25 : frame_time;
        while (accumulator >= dt && steps < 60) { // fixed steps: the simulation never sees frame_time
            game_time += dt;
            character_pose(game_time, pos, quat, vel, angvel); // the game moves the character...
            if (!check(ash_set_body_pose(cape.sheet, character, pos, quat, vel, angvel), cape, "ash_set_body_pose")) return 1;
            for (Cloth *c : cloths) {                          // ...and every sheet steps
                if (!check(ash_step(c->sheet), *c, "ash_step")) return 1;
                ash_stats st = ash_get_stats(c->sheet);
                if (st.active_points > c->most_points) c->most_points = st.active_points;
                c->deferred += st.deferred;
            }
            accumulator -= dt;
            steps++;
        }
        for (Cloth *c : cloths)
            if (!upload(*c)) return 1;
    }

    int failures = 0;
    for (Cloth *c : cloths) {
        ash_desc cd = ash_get_desc(c->sheet);
        std::printf("%-10s %4d points at most (budget %d, %lld split candidates waited, counted per sub-step), %d vertex uploads, %d index uploads\n",
                    c->name, c->most_points, cd.max_points, static_cast<long long>(c->deferred), c->vertex_uploads, c->index_uploads);
        if (c->most_points > cd.max_points) { std::fprintf(stderr, "%s: over its budget\n", c->name); failures++; }
        for (size_t k = 0; k < c->vertices.size(); k++)
            if (!std::isfinite(c->vertices[k])) { std::fprintf(stderr, "%s: a vertex is not finite\n", c->name); failures++; break; }
    }
    // the cape's top edge is on the character's shoulders
    double shoulder = shoulder_distance();
    std::printf("cape: a pinned point of its top edge %.6f m from the character's centre (%.6f m at the start)\n", shoulder, shoulder0);
    if (std::fabs(shoulder - shoulder0) > 1e-9) { std::fprintf(stderr, "cape: the pin slipped\n"); failures++; }
    // the table holds the tablecloth's weight once it has settled on it
    int contacts = 0;
    double impulse[3];
    ash_get_body_contacts(table.sheet, table_id, &contacts, impulse);
    std::printf("table: %d contacts in the last step, carrying %.3f N (the cloth weighs %.3f N)\n", contacts,
                impulse[2] / dt, 0.2 * 9.81);
    if (contacts == 0 || !(impulse[2] > 0)) { std::fprintf(stderr, "tablecloth: nothing touches the table\n"); failures++; }
    for (Cloth *c : cloths) ash_destroy(c->sheet);
    return failures ? 1 : 0;
}
