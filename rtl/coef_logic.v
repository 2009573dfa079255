// Coefficient unit of node set 1, /3 paper-combined: A, B, C, D by shifts and adds,
// every result fitted to the 26-bit internal word (saturating).
module coef_logic (
  input signed [25:0] n0,
  input signed [25:0] n1,
  input signed [25:0] n2,
  input signed [25:0] n3,
  output signed [25:0] a, b, c, d
);
  function signed [25:0] fit;
    input signed [41:0] v;
    begin
      if (&v[41:25] || ~|v[41:25]) fit = v[25:0];
      else if (v[41]) fit = {1'b1, {25{1'b0}}};
      else fit = {1'b0, {25{1'b1}}};
    end
  endfunction
  wire signed [41:0] t4_w = n0 <<< 1;
  wire signed [25:0] t4 = fit(t4_w);
  wire signed [41:0] t5_w = n0 + t4;
  wire signed [25:0] t5 = fit(t5_w);
  wire signed [41:0] t6_w = n0 <<< 2;
  wire signed [25:0] t6 = fit(t6_w);
  wire signed [41:0] t7_w = t5 + t6;
  wire signed [25:0] t7 = fit(t7_w);
  wire signed [41:0] t8_w = t7 - n3;
  wire signed [25:0] t8 = fit(t8_w);
  wire signed [41:0] t9_w = n2 <<< 1;
  wire signed [25:0] t9 = fit(t9_w);
  wire signed [41:0] t10_w = n2 <<< 3;
  wire signed [25:0] t10 = fit(t10_w);
  wire signed [41:0] t11_w = t9 + t10;
  wire signed [25:0] t11 = fit(t11_w);
  wire signed [41:0] t12_w = t8 + t11;
  wire signed [25:0] t12 = fit(t12_w);
  wire signed [41:0] t13_w = n1 <<< 4;
  wire signed [25:0] t13 = fit(t13_w);
  wire signed [41:0] t14_w = t12 - t13;
  wire signed [25:0] t14 = fit(t14_w);
  wire signed [41:0] t15_w = t14 <<< 1;
  wire signed [25:0] t15 = fit(t15_w);
  wire signed [41:0] t16_w = n0 <<< 1;
  wire signed [25:0] t16 = fit(t16_w);
  wire signed [41:0] t17_w = n0 + t16;
  wire signed [25:0] t17 = fit(t17_w);
  wire signed [41:0] t18_w = -t17;
  wire signed [25:0] t18 = fit(t18_w);
  wire signed [41:0] t19_w = t18 + n3;
  wire signed [25:0] t19 = fit(t19_w);
  wire signed [41:0] t20_w = n2 <<< 1;
  wire signed [25:0] t20 = fit(t20_w);
  wire signed [41:0] t21_w = n2 <<< 2;
  wire signed [25:0] t21 = fit(t21_w);
  wire signed [41:0] t22_w = t20 + t21;
  wire signed [25:0] t22 = fit(t22_w);
  wire signed [41:0] t23_w = t19 - t22;
  wire signed [25:0] t23 = fit(t23_w);
  wire signed [41:0] t24_w = n1 <<< 3;
  wire signed [25:0] t24 = fit(t24_w);
  wire signed [41:0] t25_w = t23 + t24;
  wire signed [25:0] t25 = fit(t25_w);
  wire signed [25:0] t26 = t25 >>> 1;
  wire signed [25:0] t27 = t25 >>> 3;
  wire signed [25:0] t28 = t25 >>> 5;
  wire signed [25:0] t29 = t25 >>> 7;
  wire signed [41:0] t30_w = t26 - t27;
  wire signed [25:0] t30 = fit(t30_w);
  wire signed [41:0] t31_w = t30 - t28;
  wire signed [25:0] t31 = fit(t31_w);
  wire signed [41:0] t32_w = t31 - t29;
  wire signed [25:0] t32 = fit(t32_w);
  wire signed [41:0] t33_w = t32 <<< 3;
  wire signed [25:0] t33 = fit(t33_w);
  wire signed [41:0] t34_w = n0 <<< 2;
  wire signed [25:0] t34 = fit(t34_w);
  wire signed [41:0] t35_w = n0 + t34;
  wire signed [25:0] t35 = fit(t35_w);
  wire signed [41:0] t36_w = n0 <<< 4;
  wire signed [25:0] t36 = fit(t36_w);
  wire signed [41:0] t37_w = t35 + t36;
  wire signed [25:0] t37 = fit(t37_w);
  wire signed [41:0] t38_w = -t37;
  wire signed [25:0] t38 = fit(t38_w);
  wire signed [41:0] t39_w = t38 + n3;
  wire signed [25:0] t39 = fit(t39_w);
  wire signed [41:0] t40_w = n2 <<< 2;
  wire signed [25:0] t40 = fit(t40_w);
  wire signed [41:0] t41_w = n2 <<< 3;
  wire signed [25:0] t41 = fit(t41_w);
  wire signed [41:0] t42_w = t40 + t41;
  wire signed [25:0] t42 = fit(t42_w);
  wire signed [41:0] t43_w = t39 - t42;
  wire signed [25:0] t43 = fit(t43_w);
  wire signed [41:0] t44_w = n1 <<< 5;
  wire signed [25:0] t44 = fit(t44_w);
  wire signed [41:0] t45_w = t43 + t44;
  wire signed [25:0] t45 = fit(t45_w);
  wire signed [25:0] t46 = t45 >>> 1;
  wire signed [25:0] t47 = t45 >>> 3;
  wire signed [25:0] t48 = t45 >>> 5;
  wire signed [25:0] t49 = t45 >>> 7;
  wire signed [41:0] t50_w = t46 - t47;
  wire signed [25:0] t50 = fit(t50_w);
  wire signed [41:0] t51_w = t50 - t48;
  wire signed [25:0] t51 = fit(t51_w);
  wire signed [41:0] t52_w = t51 - t49;
  wire signed [25:0] t52 = fit(t52_w);
  assign a = t33;
  assign b = t15;
  assign c = t52;
  assign d = n0;
endmodule
