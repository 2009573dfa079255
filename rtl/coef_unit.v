// The coefficient unit as a stream unit: one interval a cycle, latency 1 cycle.
module coef_unit (
  input clk,
  input rst,
  input in_valid,
  output in_ready,
  input signed [25:0] n0,
  input signed [25:0] n1,
  input signed [25:0] n2,
  input signed [25:0] n3,
  output reg out_valid,
  output reg signed [25:0] a, b, c, d
);
  wire signed [25:0] a_c, b_c, c_c, d_c;
  coef_logic logic_ (.n0(n0), .n1(n1), .n2(n2), .n3(n3), .a(a_c), .b(b_c), .c(c_c), .d(d_c));
  assign in_ready = 1'b1;
  always @(posedge clk) begin
    if (rst) out_valid <= 1'b0;
    else out_valid <= in_valid;
    if (in_valid) begin
      a <= a_c; b <= b_c; c <= c_c; d <= d_c;
    end
  end
endmodule
