// Locations of test inputs, fixed at configure time.
#pragma once

#include <string>

namespace fmpc::testing {

/// ../shared/data (the shared test data sets), e.g. SharedData("racetracks/Monza.csv").
std::string SharedData(const std::string& relative);

/// A file of this source tree, e.g. SourceFile("scenarios/paper.yaml").
std::string SourceFile(const std::string& relative);

}  // namespace fmpc::testing
