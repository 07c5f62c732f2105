#pragma once
// The operator of the card rig as the pick-and-place program sees them (parallel-manipulator paper,
// sec. 4 and 6): the program asks, the person acts. On the real rig a console prompt and the person's
// hands answer; in the twin the simulated operator (sim/) does, so the program is the same in both.
#include <string>
#include <vector>

namespace twinrig::control {

class CardOperatorIO {
 public:
  virtual ~CardOperatorIO() = default;
  /// Asks the operator to lay the cards out on the table; returns once they lie there.
  virtual void lay_out_cards() = 0;
  /// Shows the operator the recognised cards numbered 1, 2, ... in this order (the paper's Fig. 18) and
  /// asks for the next wanted card; returns once the operator holds up that many fingers to the webcam
  /// (a fist when the wanted card is not among them).
  virtual void ask_for_card(const std::vector<std::string>& numbered_labels) = 0;
  /// The count named no card to pick (none numbered so, or one already placed): asks the operator to show
  /// the same wish once more; returns once the hand is up again.
  virtual void ask_again() = 0;
  /// The count has been read: the operator lowers the hand.
  virtual void end_request() = 0;
};

}  // namespace twinrig::control
