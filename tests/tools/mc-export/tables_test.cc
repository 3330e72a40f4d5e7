// CSV and TRC text details: quoting of names, empty fields for NaN, shortest
// exact numbers.

#include "tools/mc-export/tables.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace mc {
namespace {

LabelsData TwoMarkers(const std::string& first_name) {
  LabelsData labels;
  labels.trial.frame_rate_hz = 100;
  labels.trial.frame_index = {4, 5};
  labels.num_frames = 2;
  labels.marker_names = {first_name, "B"};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  labels.position = {0.1, 0.2, 0.3, nan, nan, nan, 1.0 / 3, -0.0, 1e-300, 4, 5, 6};
  return labels;
}

TEST(TablesTest, CsvNumbersAreShortestExactAndNanIsEmpty) {
  EXPECT_EQ(CsvNumber(0.1), "0.1");
  EXPECT_EQ(CsvNumber(-0.0), "0");
  EXPECT_EQ(CsvNumber(std::nan("")), "");
  EXPECT_EQ(std::strtod(CsvNumber(1.0 / 3).c_str(), nullptr), 1.0 / 3);
  EXPECT_EQ(CsvNumber(1e-300), "1e-300");
}

TEST(TablesTest, LabelsCsv) {
  const std::string text = LabelsCsv(TwoMarkers("A"), 0, 2);
  EXPECT_EQ(text,
            "frame,time_s,A_x_m,A_y_m,A_z_m,B_x_m,B_y_m,B_z_m\n"
            "4,0.04,0.1,0.2,0.3,,,\n"
            "5,0.05,0.3333333333333333,0,1e-300,4,5,6\n");
  EXPECT_EQ(CsvFieldCount(text), 8);
  EXPECT_EQ(LabelsCsv(TwoMarkers("A"), 1, 2).find("4,0.04"), std::string::npos);
}

TEST(TablesTest, CsvQuotesNamesWithCommasAndQuotes) {
  const std::string text = LabelsCsv(TwoMarkers("knee, \"left\""), 0, 1);
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "frame,time_s,\"knee, \"\"left\"\"_x_m\",\"knee, \"\"left\"\"_y_m\","
            "\"knee, \"\"left\"\"_z_m\",B_x_m,B_y_m,B_z_m");
  EXPECT_EQ(CsvFieldCount(text), 8);
}

TEST(TablesTest, TrcLayout) {
  const std::string text =
      LabelsTrc(TwoMarkers("A\tx"), 0, 2, "t.trc", Eigen::Matrix3d::Identity(), 1000, "mm");
  EXPECT_EQ(text,
            "PathFileType\t4\t(X/Y/Z)\tt.trc\n"
            "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\t"
            "OrigDataStartFrame\tOrigNumFrames\n"
            "100\t100\t2\t2\tmm\t100\t5\t2\n"
            "Frame#\tTime\tA_x\t\t\tB\t\t\n"
            "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
            "\n"
            "5\t0.04\t100\t200\t300\t\t\t\n"
            "6\t0.05\t333.3333333333333\t0\t1e-297\t4000\t5000\t6000\n");
}

}  // namespace
}  // namespace mc
