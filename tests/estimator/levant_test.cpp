#include "derivlab/estimator/levant.h"
#include <gtest/gtest.h>
