// Native OMPL (C++ library) on one crrt map: RRT, RRTstar, InformedRRTstar, BITstar and
// RRTConnect, timed to their first exact solution and (the optimising ones) run for a
// fixed time to their best solution. Built by build.sh, driven by compare.py.
//
// Semantics are crrt's (SPEC §3): the robot is a disc of radius r; a state is valid when
// the disc lies inside the map rectangle (the border is a wall) and keeps a distance
// > r from every occupied cell (a cell is the closed square it covers; touching is a
// collision, as in crrt's capsule test). The test is exact: a per-cell lower bound on the
// distance to the nearest occupied cell (the Euclidean distance transform of the
// occupancy dilated by one cell) answers most states in O(1), the rest are checked
// against every occupied cell within reach. Motions are checked by OMPL's
// DiscreteMotionValidator every `--motion-res` mm (crrt checks the exact capsule; with
// 1 mm between discs of radius 10 mm the swept shape the discs miss is < 0.013 mm deep).
//
// Timing: each run gets a fresh ProblemDefinition and planner; the clock runs from just
// before planner->setup() to the return of planner->solve() (map loading, the distance
// transform and the SpaceInformation set-up are excluded, as crrt's timing excludes map
// loading and indexing). Single-threaded. `time_s` is wall-clock time (crrt's is too);
// `cpu_time_s` the thread's CPU time. First-solution runs stop at the first exact
// solution or after --first-limit wall seconds; anytime runs after --anytime seconds of
// the thread's CPU time (so a loaded machine does not shorten OMPL's budget).
//
// Output: one JSON object on --out with every run (see write_json below).

#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>
#include <ompl/config.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace
{
    // ------------------------------------------------------------------ the map

    struct Grid
    {
        int w = 0, h = 0;
        double res = 1.0;           // mm per cell
        std::vector<uint8_t> occ;   // row 0 = bottom (y up), 1 = occupied
        std::vector<float> lower;   // per cell: lower bound (cells) on the distance to occupancy

        bool occupied(int c, int r) const { return occ[static_cast<size_t>(r) * w + c] != 0; }
    };

    // Reads a binary PGM (P5, maxval 255): value < 128 is an obstacle (crrt's rule).
    Grid read_pgm(const std::string &path, double res)
    {
        std::ifstream f(path, std::ios::binary);
        if (!f)
            throw std::runtime_error("cannot open map " + path);
        auto token = [&]() {
            std::string t;
            char ch;
            while (f.get(ch))
            {
                if (ch == '#')
                {
                    std::string rest;
                    std::getline(f, rest);
                    continue;
                }
                if (std::isspace(static_cast<unsigned char>(ch)))
                {
                    if (!t.empty())
                        break;
                    continue;
                }
                t.push_back(ch);
            }
            return t;
        };
        if (token() != "P5")
            throw std::runtime_error(path + ": not a binary PGM (P5)");
        Grid g;
        g.w = std::stoi(token());
        g.h = std::stoi(token());
        int maxval = std::stoi(token());
        if (g.w <= 0 || g.h <= 0 || maxval != 255)
            throw std::runtime_error(path + ": expected a positive size and maxval 255");
        std::vector<uint8_t> px(static_cast<size_t>(g.w) * g.h);
        f.read(reinterpret_cast<char *>(px.data()), static_cast<std::streamsize>(px.size()));
        if (f.gcount() != static_cast<std::streamsize>(px.size()))
            throw std::runtime_error(path + ": truncated pixel data");
        g.res = res;
        g.occ.assign(px.size(), 0);
        for (int r = 0; r < g.h; ++r)      // image row r is world row h-1-r
            for (int c = 0; c < g.w; ++c)
                g.occ[static_cast<size_t>(g.h - 1 - r) * g.w + c] = px[static_cast<size_t>(r) * g.w + c] < 128;
        return g;
    }

    // 1D squared Euclidean distance transform (Felzenszwalb & Huttenlocher).
    void edt_1d(const std::vector<double> &f, std::vector<double> &d, int n)
    {
        std::vector<int> v(n);
        std::vector<double> z(n + 1);
        int k = 0;
        v[0] = 0;
        z[0] = -std::numeric_limits<double>::infinity();
        z[1] = std::numeric_limits<double>::infinity();
        for (int q = 1; q < n; ++q)
        {
            auto meet = [&](int p) { return ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * q - 2.0 * p); };
            double s = meet(v[k]);
            while (s <= z[k])  // z[0] = -inf ends the loop (f is finite)
            {
                --k;
                s = meet(v[k]);
            }
            ++k;
            v[k] = q;
            z[k] = s;
            z[k + 1] = std::numeric_limits<double>::infinity();
        }
        k = 0;
        for (int q = 0; q < n; ++q)
        {
            while (z[k + 1] < q)
                ++k;
            double dq = q - v[k];
            d[q] = dq * dq + f[v[k]];
        }
    }

    // lower[c] = min over occupied o of dist(square c, square o) in cells: the distance
    // between cell centres to the occupancy dilated by one cell (3 x 3).
    void build_lower_bound(Grid &g)
    {
        const double inf = 1e20;
        int w = g.w, h = g.h;
        std::vector<double> grid(static_cast<size_t>(w) * h, inf);
        for (int r = 0; r < h; ++r)
            for (int c = 0; c < w; ++c)
                if (g.occupied(c, r))
                    for (int dr = -1; dr <= 1; ++dr)
                        for (int dc = -1; dc <= 1; ++dc)
                        {
                            int rr = r + dr, cc = c + dc;
                            if (rr >= 0 && rr < h && cc >= 0 && cc < w)
                                grid[static_cast<size_t>(rr) * w + cc] = 0.0;
                        }
        std::vector<double> f(std::max(w, h)), d(std::max(w, h));
        for (int c = 0; c < w; ++c)
        {
            for (int r = 0; r < h; ++r)
                f[r] = grid[static_cast<size_t>(r) * w + c];
            edt_1d(f, d, h);
            for (int r = 0; r < h; ++r)
                grid[static_cast<size_t>(r) * w + c] = d[r];
        }
        for (int r = 0; r < h; ++r)
        {
            for (int c = 0; c < w; ++c)
                f[c] = grid[static_cast<size_t>(r) * w + c];
            edt_1d(f, d, w);
            for (int c = 0; c < w; ++c)
                grid[static_cast<size_t>(r) * w + c] = d[c];
        }
        g.lower.resize(grid.size());
        for (size_t i = 0; i < grid.size(); ++i)
            g.lower[i] = grid[i] >= inf * 0.5 ? 1e9f : static_cast<float>(std::sqrt(grid[i]));
    }

    // ------------------------------------------------------------------ validity

    class DiscValidity : public ob::StateValidityChecker
    {
    public:
        DiscValidity(const ob::SpaceInformationPtr &si, const Grid &g, double radius)
          : ob::StateValidityChecker(si), g_(g), r_(radius)
        {
        }

        bool isValid(const ob::State *s) const override
        {
            ++calls;
            const auto *v = s->as<ob::RealVectorStateSpace::StateType>()->values;
            return free(v[0], v[1]);
        }

        // The disc of radius r at (x, y) mm is inside the map and clear of every
        // occupied cell (distance > r).
        bool free(double x, double y) const
        {
            double wmm = g_.w * g_.res, hmm = g_.h * g_.res;
            if (!(x - r_ >= 0.0 && x + r_ <= wmm && y - r_ >= 0.0 && y + r_ <= hmm))
                return false;
            double rc = r_ / g_.res;  // radius in cells
            double xc = x / g_.res, yc = y / g_.res;
            int c = std::min(static_cast<int>(xc), g_.w - 1);
            int r = std::min(static_cast<int>(yc), g_.h - 1);
            double lb = g_.lower[static_cast<size_t>(r) * g_.w + c];
            if (lb > rc)
                return true;
            if (lb + std::sqrt(2.0) <= rc)
                return false;
            // Exact: every occupied cell whose square may come within rc.
            int c0 = std::max(0, static_cast<int>(std::floor(xc - rc)) - 1);
            int c1 = std::min(g_.w - 1, static_cast<int>(std::floor(xc + rc)) + 1);
            int r0 = std::max(0, static_cast<int>(std::floor(yc - rc)) - 1);
            int r1 = std::min(g_.h - 1, static_cast<int>(std::floor(yc + rc)) + 1);
            double rc2 = rc * rc;
            for (int rr = r0; rr <= r1; ++rr)
            {
                double dy = std::max({double(rr) - yc, 0.0, yc - double(rr + 1)});
                if (dy * dy > rc2)
                    continue;
                for (int cc = c0; cc <= c1; ++cc)
                {
                    if (!g_.occupied(cc, rr))
                        continue;
                    double dx = std::max({double(cc) - xc, 0.0, xc - double(cc + 1)});
                    if (dx * dx + dy * dy <= rc2)
                        return false;
                }
            }
            return true;
        }

        // The same predicate by brute force over every occupied cell (no lower bound):
        // the oracle of --self-test.
        bool free_brute(double x, double y) const
        {
            double wmm = g_.w * g_.res, hmm = g_.h * g_.res;
            if (!(x - r_ >= 0.0 && x + r_ <= wmm && y - r_ >= 0.0 && y + r_ <= hmm))
                return false;
            for (int rr = 0; rr < g_.h; ++rr)
                for (int cc = 0; cc < g_.w; ++cc)
                {
                    if (!g_.occupied(cc, rr))
                        continue;
                    double lo_x = cc * g_.res, hi_x = (cc + 1) * g_.res;
                    double lo_y = rr * g_.res, hi_y = (rr + 1) * g_.res;
                    double dx = std::max({lo_x - x, 0.0, x - hi_x});
                    double dy = std::max({lo_y - y, 0.0, y - hi_y});
                    if (dx * dx + dy * dy <= r_ * r_)
                        return false;
                }
            return true;
        }

        mutable unsigned long long calls = 0;

    private:
        const Grid &g_;
        double r_;
    };

    // ------------------------------------------------------------------ options

    struct Options
    {
        std::string map;
        double res = 1.0;
        double sx = 20, sy = 20, gx = 990, gy = 990;
        double radius = 10.0;
        double range = 30.0;
        double motion_res = 1.0;
        std::vector<std::string> planners{"RRT", "RRTstar", "InformedRRTstar", "BITstar", "RRTConnect"};
        std::vector<std::string> anytime{"RRTstar", "InformedRRTstar", "BITstar"};
        int repeats = 1;
        unsigned long seed = 1;
        double first_limit = 10.0;
        double anytime_s = 1.0;
        std::string out;
        int self_test = 0;
    };

    std::vector<std::string> split(const std::string &s)
    {
        std::vector<std::string> out;
        std::stringstream ss(s);
        std::string t;
        while (std::getline(ss, t, ','))
            if (!t.empty())
                out.push_back(t);
        return out;
    }

    void parse_point(const std::string &s, double &x, double &y)
    {
        auto p = split(s);
        if (p.size() != 2)
            throw std::runtime_error("expected X,Y, got `" + s + "`");
        x = std::stod(p[0]);
        y = std::stod(p[1]);
    }

    Options parse(int argc, char **argv)
    {
        Options o;
        for (int i = 1; i < argc; ++i)
        {
            std::string a = argv[i];
            auto val = [&]() -> std::string {
                if (i + 1 >= argc)
                    throw std::runtime_error(a + " needs a value");
                return argv[++i];
            };
            if (a == "--map")
                o.map = val();
            else if (a == "--resolution")
                o.res = std::stod(val());
            else if (a == "--start")
                parse_point(val(), o.sx, o.sy);
            else if (a == "--goal")
                parse_point(val(), o.gx, o.gy);
            else if (a == "--radius")
                o.radius = std::stod(val());
            else if (a == "--range")
                o.range = std::stod(val());
            else if (a == "--motion-res")
                o.motion_res = std::stod(val());
            else if (a == "--planners")
                o.planners = split(val());
            else if (a == "--anytime-planners")
                o.anytime = split(val());
            else if (a == "--repeats")
                o.repeats = std::stoi(val());
            else if (a == "--seed")
                o.seed = std::stoul(val());
            else if (a == "--first-limit")
                o.first_limit = std::stod(val());
            else if (a == "--anytime")
                o.anytime_s = std::stod(val());
            else if (a == "--out")
                o.out = val();
            else if (a == "--self-test")
                o.self_test = std::stoi(val());
            else
                throw std::runtime_error("unknown option " + a);
        }
        if (o.map.empty() || (o.out.empty() && o.self_test == 0))
            throw std::runtime_error("--map and --out (or --self-test N) are required");
        if (!(o.radius >= 0) || !(o.range > 0) || !(o.motion_res > 0) || o.repeats < 1 || !(o.res > 0))
            throw std::runtime_error("bad --radius, --range, --motion-res, --repeats or --resolution");
        return o;
    }

    ob::PlannerPtr make_planner(const std::string &name, const ob::SpaceInformationPtr &si, double range)
    {
        if (name == "RRT")
        {
            auto p = std::make_shared<og::RRT>(si);
            p->setRange(range);
            return p;
        }
        if (name == "RRTstar")
        {
            auto p = std::make_shared<og::RRTstar>(si);
            p->setRange(range);
            return p;
        }
        if (name == "InformedRRTstar")
        {
            auto p = std::make_shared<og::InformedRRTstar>(si);
            p->setRange(range);
            return p;
        }
        if (name == "RRTConnect")
        {
            auto p = std::make_shared<og::RRTConnect>(si);
            p->setRange(range);
            return p;
        }
        if (name == "BITstar")
            return std::make_shared<og::BITstar>(si);  // no range parameter
        throw std::runtime_error("unknown planner " + name);
    }

    struct Run
    {
        std::string planner, mode;
        int rep = 0;
        bool solved = false, exact = false;
        double time_s = 0, cpu_time_s = 0, length = NAN, simplified_length = NAN, simplify_time_s = NAN;
        unsigned long long states = 0, validity_calls = 0;
        size_t path_states = 0;
    };

    // CPU time of the calling thread (s): the anytime budget, so that "1 s" means one
    // second of computation whatever the machine's load.
    double thread_cpu_s()
    {
        timespec ts{};
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
        return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    }

    std::string num(double x)
    {
        if (!std::isfinite(x))
            return "null";
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.17g", x);
        return buf;
    }
}  // namespace

int main(int argc, char **argv)
{
    Options o;
    try
    {
        o = parse(argc, argv);
    }
    catch (const std::exception &e)
    {
        std::cerr << "ompl_native: " << e.what() << "\n";
        return 2;
    }
    // LOG_ERROR: OMPL 1.5 warns on every BITstar that its default k-nearest variant is
    // renamed kBITstar (it is still OMPL's default BIT*).
    ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
    ompl::RNG::setSeed(o.seed);
    Grid g;
    try
    {
        g = read_pgm(o.map, o.res);
    }
    catch (const std::exception &e)
    {
        std::cerr << "ompl_native: " << e.what() << "\n";
        return 2;
    }
    build_lower_bound(g);

    auto space = std::make_shared<ob::RealVectorStateSpace>(2);
    ob::RealVectorBounds bounds(2);
    bounds.setLow(0, 0.0);
    bounds.setHigh(0, g.w * g.res);
    bounds.setLow(1, 0.0);
    bounds.setHigh(1, g.h * g.res);
    space->setBounds(bounds);
    auto si = std::make_shared<ob::SpaceInformation>(space);
    auto checker = std::make_shared<DiscValidity>(si, g, o.radius);
    si->setStateValidityChecker(checker);
    si->setStateValidityCheckingResolution(o.motion_res / space->getMaximumExtent());
    si->setup();

    ob::ScopedState<> start(space), goal(space);
    start[0] = o.sx;
    start[1] = o.sy;
    goal[0] = o.gx;
    goal[1] = o.gy;
    if (!checker->free(o.sx, o.sy) || !checker->free(o.gx, o.gy))
    {
        std::cerr << "ompl_native: start or goal is not valid for radius " << o.radius << " on " << o.map << "\n";
        return 2;
    }

    if (o.self_test > 0)
    {
        // Random states, every other one within the radius + 2 cells of an occupied cell: the O(1) fast path must agree with
        // the brute-force predicate everywhere.
        ompl::RNG rng;
        std::vector<size_t> cells;
        for (size_t i = 0; i < g.occ.size(); ++i)
            if (g.occ[i])
                cells.push_back(i);
        int disagree = 0, blocked = 0;
        for (int k = 0; k < o.self_test; ++k)
        {
            double x = rng.uniformReal(0.0, g.w * g.res), y = rng.uniformReal(0.0, g.h * g.res);
            if (k % 2 == 1 && !cells.empty())  // near an occupied cell, within the radius + 2 cells
            {
                size_t i = cells[static_cast<size_t>(rng.uniformInt(0, static_cast<int>(cells.size()) - 1))];
                int c = static_cast<int>(i % g.w), r = static_cast<int>(i / g.w);
                double reach = o.radius + 2.0 * g.res;
                x = std::min(std::max((c + 0.5) * g.res + rng.uniformReal(-reach, reach), 0.0), g.w * g.res);
                y = std::min(std::max((r + 0.5) * g.res + rng.uniformReal(-reach, reach), 0.0), g.h * g.res);
            }
            bool fast = checker->free(x, y), brute = checker->free_brute(x, y);
            blocked += !brute;
            if (fast != brute && ++disagree <= 5)
                std::cerr << "disagree at (" << x << ", " << y << "): fast " << fast << ", brute " << brute << "\n";
        }
        std::cout << "self-test: " << o.self_test << " states, " << blocked << " blocked, " << disagree
                  << " disagreements\n";
        return disagree == 0 ? 0 : 1;
    }

    std::vector<Run> runs;
    auto one = [&](const std::string &name, const std::string &mode, int rep) {
        auto pdef = std::make_shared<ob::ProblemDefinition>(si);
        pdef->setStartAndGoalStates(start, goal);
        auto obj = std::make_shared<ob::PathLengthOptimizationObjective>(si);
        bool first = mode == "first";
        // First: any exact solution satisfies the objective (stop there); anytime: none
        // does (run for the whole time).
        obj->setCostThreshold(ob::Cost(first ? std::numeric_limits<double>::infinity() : 0.0));
        pdef->setOptimizationObjective(obj);
        auto planner = make_planner(name, si, o.range);
        planner->setProblemDefinition(pdef);
        Run run;
        run.planner = name;
        run.mode = mode;
        run.rep = rep;
        unsigned long long calls0 = checker->calls;
        double c0 = thread_cpu_s();
        double budget = o.anytime_s;
        auto ptc = first ? ob::plannerOrTerminationCondition(ob::timedPlannerTerminationCondition(o.first_limit),
                                                            ob::exactSolnPlannerTerminationCondition(pdef)) :
                           ob::PlannerTerminationCondition([c0, budget] { return thread_cpu_s() - c0 >= budget; });
        auto t0 = std::chrono::steady_clock::now();
        planner->setup();
        ob::PlannerStatus status = planner->solve(ptc);
        auto t1 = std::chrono::steady_clock::now();
        run.time_s = std::chrono::duration<double>(t1 - t0).count();
        run.cpu_time_s = thread_cpu_s() - c0;
        run.validity_calls = checker->calls - calls0;
        run.solved = static_cast<bool>(status);
        run.exact = pdef->hasExactSolution();
        ob::PlannerData pd(si);
        planner->getPlannerData(pd);
        run.states = pd.numVertices();
        if (run.exact)
        {
            auto path = pdef->getSolutionPath()->as<og::PathGeometric>();
            run.length = path->length();
            run.path_states = path->getStateCount();
            if (first)
            {
                og::PathGeometric copy(*path);
                og::PathSimplifier ps(si);
                auto s0 = std::chrono::steady_clock::now();
                ps.simplifyMax(copy);
                auto s1 = std::chrono::steady_clock::now();
                run.simplified_length = copy.length();
                run.simplify_time_s = std::chrono::duration<double>(s1 - s0).count();
            }
        }
        runs.push_back(run);
    };
    for (int rep = 0; rep < o.repeats; ++rep)
        for (const auto &p : o.planners)
            one(p, "first", rep);
    if (o.anytime_s > 0)
        for (const auto &p : o.anytime)
            one(p, "anytime", 0);

    std::ostringstream js;
    js << "{\n  \"ompl_version\": \"" << OMPL_VERSION << "\",\n  \"map\": \"" << o.map << "\",\n"
       << "  \"seed\": " << o.seed << ",\n  \"radius\": " << num(o.radius) << ",\n  \"range\": " << num(o.range)
       << ",\n  \"motion_res_mm\": " << num(o.motion_res) << ",\n  \"runs\": [\n";
    for (size_t i = 0; i < runs.size(); ++i)
    {
        const Run &r = runs[i];
        js << "    {\"planner\": \"" << r.planner << "\", \"mode\": \"" << r.mode << "\", \"rep\": " << r.rep
           << ", \"solved\": " << (r.solved ? "true" : "false") << ", \"exact\": " << (r.exact ? "true" : "false")
           << ", \"time_s\": " << num(r.time_s) << ", \"cpu_time_s\": " << num(r.cpu_time_s)
           << ", \"length\": " << num(r.length)
           << ", \"simplified_length\": " << num(r.simplified_length)
           << ", \"simplify_time_s\": " << num(r.simplify_time_s) << ", \"graph_states\": " << r.states
           << ", \"path_states\": " << r.path_states << ", \"validity_calls\": " << r.validity_calls << "}"
           << (i + 1 < runs.size() ? "," : "") << "\n";
    }
    js << "  ]\n}\n";
    std::string tmp = o.out + ".tmp";
    {
        std::ofstream f(tmp);
        f << js.str();
        if (!f)
        {
            std::cerr << "ompl_native: cannot write " << tmp << "\n";
            return 2;
        }
    }
    if (std::rename(tmp.c_str(), o.out.c_str()) != 0)
    {
        std::cerr << "ompl_native: cannot rename " << tmp << "\n";
        return 2;
    }
    return 0;
}
